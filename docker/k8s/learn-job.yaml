# A client of the tier, in the cluster: the same run as docker/compose.yaml's
# learn service, over the three replicas. SIGMAD_ADDR lists every replica by
# its stable name (sigmad-N.SERVICE:PORT); list them the same way in every
# client, since placement hashes these names. Both streams share the first
# tag d1, which places them, and so the learning job, on one replica. It
# waits up to 5 minutes for every replica to answer a ping first.
#   kubectl apply -f docker/k8s/learn-job.yaml
#   kubectl logs -f job/sigmad-learn
apiVersion: batch/v1
kind: Job
metadata:
  name: sigmad-learn
  labels:
    app.kubernetes.io/name: sigmad-learn
spec:
  backoffLimit: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sigmad-learn
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: learn
          image: sigmad:local
          imagePullPolicy: IfNotPresent
          env:
            - name: SIGMAD_ADDR
              value: sigmad-0.sigmad:7474,sigmad-1.sigmad:7474,sigmad-2.sigmad:7474
            - name: SIGMAD_TOKEN_FILE
              value: /run/secrets/sigmad/token
          volumeMounts:
            - name: token
              mountPath: /run/secrets/sigmad
              readOnly: true
          workingDir: /tmp
          command: ["/bin/sh", "-ec"]
          args:
            - |
              for i in $(seq 60); do sigmactl ping >/dev/null 2>&1 && break; sleep 5; done
              sigmactl ping
              sigmactl generate --preset d1 -n 5 -t 100 --seed 1 --out train.json
              sigmactl generate --preset d1 -n 20 -t 300 --seed 2 --out test.json
              sigmactl close --tag d1
              sigmactl stream train.json --tag d1 --tag d1-train
              sigmactl stream test.json --tag d1 --tag d1-test
              sigmactl learn --train-tag d1-train --test-tag d1-test --method fd --follow --out model.json
              sigmactl jobs
      volumes:
        - name: token
          secret:
            secretName: sigmad-token
            defaultMode: 0440
