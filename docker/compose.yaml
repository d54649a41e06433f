# The daemon plus a one-shot client job that streams d1 training and test
# data, learns through the daemon and prints the learned covariances.
#   SIGMAD_TOKEN=$(openssl rand -hex 16) docker compose -f docker/compose.yaml up
services:
  sigmad:
    image: sigmad:local
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      SIGMAD_TOKEN: ${SIGMAD_TOKEN:?set SIGMAD_TOKEN}
    volumes:
      - sigmad-data:/data
    ports:
      - "127.0.0.1:7474:7474"

  learn:
    image: sigmad:local
    depends_on:
      sigmad:
        condition: service_healthy
    environment:
      SIGMAD_ADDR: sigmad:7474
      SIGMAD_TOKEN: ${SIGMAD_TOKEN}
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >
        cd /tmp &&
        sigmactl generate --preset d1 -n 5 -t 100 --seed 1 --out train.json &&
        sigmactl generate --preset d1 -n 20 -t 300 --seed 2 --out test.json &&
        sigmactl stream train.json --tag train &&
        sigmactl stream test.json --tag test &&
        sigmactl learn --train-tag train --test-tag test --method fd --follow &&
        sigmactl model --job j-1
    restart: "no"

volumes:
  sigmad-data:
