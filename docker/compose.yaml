# The daemon plus a one-shot client job that streams d1 training and test
# data, learns through the daemon and prints the learned covariances. The
# sessions live in the volume: a re-run closes the last run's first.
#   SIGMAD_TOKEN=$(openssl rand -hex 16) docker compose -f docker/compose.yaml up
# (or docker-compose, v1). SIGMAD_IMAGE names the image (default
# sigmad:local, built from this tree if missing) and SIGMAD_PORT the port
# published on 127.0.0.1 (default 7474); scripts/image_test.sh sets both.
services:
  sigmad:
    image: ${SIGMAD_IMAGE:-sigmad:local}
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      SIGMAD_TOKEN: ${SIGMAD_TOKEN:?set SIGMAD_TOKEN}
    volumes:
      - sigmad-data:/data
    ports:
      - "127.0.0.1:${SIGMAD_PORT:-7474}:7474"

  learn:
    image: ${SIGMAD_IMAGE:-sigmad:local}
    depends_on:
      sigmad:
        condition: service_healthy
    environment:
      SIGMAD_ADDR: sigmad:7474
      SIGMAD_TOKEN: ${SIGMAD_TOKEN}
    working_dir: /tmp
    # One sigmactl command a line, run in order by `sh -e` (it stops at the
    # first failure). Plain words only, no quotes or shell syntax:
    # tests/integration/sigmactl_online_test.cpp runs these exact lines
    # against a test daemon, with only the address and /tmp replaced.
    entrypoint: ["/bin/sh", "-ec"]
    command:
      - |
        sigmactl generate --preset d1 -n 5 -t 100 --seed 1 --out train.json
        sigmactl generate --preset d1 -n 20 -t 300 --seed 2 --out test.json
        sigmactl close --tag train
        sigmactl close --tag test
        sigmactl stream train.json --tag train
        sigmactl stream test.json --tag test
        sigmactl learn --train-tag train --test-tag test --method fd --follow --out model.json
        sigmactl model --job latest
    restart: "no"

volumes:
  sigmad-data:
