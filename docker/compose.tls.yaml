# TLS for compose.yaml: the daemon serves TLS only, its health check and the
# learning job connect with it.
#   SIGMAD_TLS_DIR=DIR SIGMAD_TOKEN=... docker compose -f docker/compose.yaml \
#     -f docker/compose.tls.yaml up
# DIR holds ca.crt, tls.crt (naming DNS:sigmad, the job's address, and
# IP:127.0.0.1, the health check's) and tls.key, readable by uid 10001
# (docs/scale-out.md, "TLS", makes them with openssl).
services:
  sigmad:
    # After the image's entrypoint (sigmad --listen 0.0.0.0:7474 ...).
    command: ["--tls-cert", "/run/secrets/sigmad-tls/tls.crt",
              "--tls-key", "/run/secrets/sigmad-tls/tls.key"]
    environment:
      SIGMAD_TLS: "1"
      SIGMAD_TLS_CA: /run/secrets/sigmad-tls/ca.crt
    volumes:
      - ${SIGMAD_TLS_DIR:?set SIGMAD_TLS_DIR}:/run/secrets/sigmad-tls:ro

  learn:
    environment:
      SIGMAD_TLS: "1"
      SIGMAD_TLS_CA: /run/secrets/sigmad-tls/ca.crt
    volumes:
      - ${SIGMAD_TLS_DIR}:/run/secrets/sigmad-tls:ro
