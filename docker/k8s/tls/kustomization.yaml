# kubectl apply -k docker/k8s/tls: the tier of docker/k8s with TLS on the
# wire. The Secret sigmad-tls is created by hand first, with the files
# tls.crt (naming every replica, sigmad-0.sigmad, ..., and 127.0.0.1 for the
# probes), tls.key and ca.crt (docs/scale-out.md, "TLS"):
#   kubectl create secret generic sigmad-tls --from-file=tls.crt=server.crt \
#     --from-file=tls.key=server.key --from-file=ca.crt=ca.crt
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../
patches:
  - path: statefulset-tls.yaml
