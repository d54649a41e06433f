# kubectl apply -k docker/k8s: the tier (Service and StatefulSet). The
# Secret is created by hand first (secret.yaml says how) and the client Job
# applied when wanted, so neither is listed here.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - service.yaml
  - statefulset.yaml
