# sigmad in a container: a build stage that installs the Debian packages with
# the project's own setup script (the same one CI runs) and builds Release,
# and a runtime stage with the two binaries and their shared libraries.
#   docker build -f docker/Dockerfile -t sigmad .
#   docker run -e SIGMAD_TOKEN=... -p 7474:7474 -v sigmad-data:/data sigmad
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/setup.sh scripts/setup.sh
RUN bash scripts/setup.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DSIGMAD_BUILD_TESTS=OFF -DSIGMAD_BUILD_BENCHMARKS=OFF \
 && cmake --build build \
 && cmake --install build --prefix /opt/sigmad

FROM debian:bookworm-slim AS runtime
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends \
      libcholmod3 libccolamd2 libspdlog1.10 libfmt9 \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --gid 10001 sigmad \
 && useradd --uid 10001 --gid 10001 --no-create-home --home-dir /data \
      --shell /usr/sbin/nologin sigmad \
 && mkdir -p /data && chown sigmad:sigmad /data
COPY --from=build /opt/sigmad/bin/ /usr/local/bin/
USER sigmad
VOLUME /data
EXPOSE 7474
ENV SIGMAD_ADDR=127.0.0.1:7474
# Inside the container the daemon listens on all interfaces, which sigmad only
# allows with a token: give it as SIGMAD_TOKEN, or as a secret file named by
# SIGMAD_TOKEN_FILE (-e SIGMAD_TOKEN_FILE=/run/secrets/sigmad_token), which
# the daemon and the health check's sigmactl both read.
# The daemon runs as uid:gid 10001:10001; a bind-mounted /data must be
# writable by it (chown -R 10001:10001 DIR), a named volume already is.
HEALTHCHECK --interval=10s --timeout=3s --retries=3 \
  CMD ["sigmactl", "ping", "--addr", "127.0.0.1:7474"]
ENTRYPOINT ["sigmad", "--listen", "0.0.0.0:7474", "--data-dir", "/data"]
