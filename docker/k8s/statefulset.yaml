# The daemon tier: N replicas of the image docker/Dockerfile builds, each
# with its own volume for --data-dir (the image's entrypoint runs
# `sigmad --listen 0.0.0.0:7474 --data-dir /data`), the token from the
# Secret sigmad-token as a file (SIGMAD_TOKEN_FILE, read by the daemon and
# by the probes' sigmactl alike) and health by `sigmactl ping`.
# Replicas share nothing: a session lives on the one replica its client
# placed it on (README, "The daemon tier (Kubernetes)").
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: sigmad
  labels:
    app.kubernetes.io/name: sigmad
spec:
  serviceName: sigmad
  replicas: 3
  # Replicas do not wait for each other to start or stop.
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: sigmad
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sigmad
    spec:
      # The image's user; fsGroup makes the volume and the token file
      # readable and writable by it.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      # SIGTERM drains the daemon (requests in flight are answered, the
      # store is synced); give it time before the SIGKILL.
      terminationGracePeriodSeconds: 60
      containers:
        - name: sigmad
          # Build it (docker build -f docker/Dockerfile -t sigmad:local .)
          # and load or push it where the cluster pulls from.
          image: sigmad:local
          imagePullPolicy: IfNotPresent
          # Added to the image's entrypoint, e.g. "--compute-threads", "4".
          args: []
          env:
            - name: SIGMAD_TOKEN_FILE
              value: /run/secrets/sigmad/token
          ports:
            - name: rpc
              containerPort: 7474
          volumeMounts:
            - name: data
              mountPath: /data
            - name: token
              mountPath: /run/secrets/sigmad
              readOnly: true
          # A restart replays the store before it listens: allow up to
          # 5 minutes for that before liveness applies.
          startupProbe:
            exec:
              command: ["sigmactl", "ping", "--addr", "127.0.0.1:7474",
                        "--timeout", "3"]
            periodSeconds: 5
            timeoutSeconds: 5
            failureThreshold: 60
          readinessProbe:
            exec:
              command: ["sigmactl", "ping", "--addr", "127.0.0.1:7474",
                        "--timeout", "3"]
            periodSeconds: 5
            timeoutSeconds: 5
            failureThreshold: 2
          livenessProbe:
            exec:
              command: ["sigmactl", "ping", "--addr", "127.0.0.1:7474",
                        "--timeout", "3"]
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          # The daemon refuses growth past half its cgroup's memory limit
          # (--max-memory-bytes) instead of being killed: set a limit.
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 4Gi
      volumes:
        - name: token
          secret:
            secretName: sigmad-token
            defaultMode: 0440
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
