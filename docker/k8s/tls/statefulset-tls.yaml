# What TLS adds to docker/k8s/statefulset.yaml: the certificate and key from
# the Secret sigmad-tls as files, the daemon's flags naming them, and
# SIGMAD_TLS / SIGMAD_TLS_CA for the probes' sigmactl (and kubectl exec).
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: sigmad
spec:
  template:
    spec:
      containers:
        - name: sigmad
          args: ["--tls-cert", "/run/secrets/sigmad-tls/tls.crt",
                 "--tls-key", "/run/secrets/sigmad-tls/tls.key"]
          env:
            - name: SIGMAD_TLS
              value: "1"
            - name: SIGMAD_TLS_CA
              value: /run/secrets/sigmad-tls/ca.crt
          volumeMounts:
            - name: tls
              mountPath: /run/secrets/sigmad-tls
              readOnly: true
      volumes:
        - name: tls
          secret:
            secretName: sigmad-tls
            defaultMode: 0440
