# Headless: no virtual IP and no load balancing. It gives each replica of
# the StatefulSet its own stable DNS name, sigmad-0.sigmad, sigmad-1.sigmad,
# ... (sigmad-N.sigmad.NAMESPACE.svc.cluster.local in full), which clients
# list in SIGMAD_ADDR; sigmactl itself picks the replica of each session.
apiVersion: v1
kind: Service
metadata:
  name: sigmad
  labels:
    app.kubernetes.io/name: sigmad
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: sigmad
  ports:
    - name: rpc
      port: 7474
      targetPort: rpc
