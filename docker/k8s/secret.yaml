# The daemons' access token. The value here is empty on purpose: applied as
# it is, every replica refuses to start ("--token-file ... is empty"), so no
# tier ever runs on a token that sits in a repository. Create the real one
# instead of applying this file:
#   kubectl create secret generic sigmad-token \
#     --from-literal=token="$(openssl rand -hex 16)"
# (or put your token below, in a copy you keep out of version control).
# Clients read the same key: see learn-job.yaml.
apiVersion: v1
kind: Secret
metadata:
  name: sigmad-token
  labels:
    app.kubernetes.io/name: sigmad
type: Opaque
stringData:
  token: ""
