# sigmad in a container: a build stage that installs the Debian packages with
# the project's own setup script (the same one CI runs) and builds Release,
# and a runtime stage with what `cmake --install --strip` puts in bin/ (the
# two stripped binaries) and share/sigmad/ (data/, which an installed
# sigmactl reads: /usr/local/bin/sigmactl -> /usr/local/share/sigmad/data),
# and the Debian packages of the shared libraries they link, found with ldd
# and listed in /usr/local/share/sigmad/runtime-packages (no compiler, no -dev
# package, no apt lists or .deb cache). scripts/image_test.sh builds and
# runs it in CI.
#   docker build --network host -f docker/Dockerfile -t sigmad .
#   docker run -e SIGMAD_TOKEN=... -p 127.0.0.1:7474:7474 -v sigmad-data:/data sigmad
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/setup.sh scripts/setup.sh
# dpkg without an fsync per file (this stage is thrown away): a minute less
# to unpack Boost's headers, more on a slow disk.
RUN echo force-unsafe-io >/etc/dpkg/dpkg.cfg.d/unsafe-io \
 && bash scripts/setup.sh --build-only && apt-get clean \
 && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DSIGMAD_BUILD_TESTS=OFF -DSIGMAD_BUILD_BENCHMARKS=OFF \
 && cmake --build build \
 && cmake --install build --prefix /opt/sigmad --strip \
 && sh docker/runtime-packages.sh /opt/sigmad/bin/* > /opt/sigmad/runtime-packages

FROM debian:bookworm-slim AS runtime
COPY --from=build /opt/sigmad/runtime-packages /usr/local/share/sigmad/
# Those of the list the base already has (libc6, libstdc++6) stay as they are.
RUN apt-get update -q \
 && xargs -a /usr/local/share/sigmad/runtime-packages \
      apt-get install -y -q --no-install-recommends --no-upgrade \
        -o Dpkg::Options::=--force-unsafe-io \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/cache/debconf/*-old /var/log/apt \
      /var/log/dpkg.log \
 && groupadd --gid 10001 sigmad \
 && useradd --uid 10001 --gid 10001 --no-create-home --home-dir /data \
      --shell /usr/sbin/nologin sigmad \
 && mkdir -p /data && chown sigmad:sigmad /data
COPY --from=build /opt/sigmad/bin/ /usr/local/bin/
COPY --from=build /opt/sigmad/share/sigmad/ /usr/local/share/sigmad/
USER sigmad
VOLUME /data
EXPOSE 7474
ENV SIGMAD_ADDR=127.0.0.1:7474
# Inside the container the daemon listens on all interfaces, which sigmad only
# allows with a token: give it as SIGMAD_TOKEN, or as a secret file named by
# SIGMAD_TOKEN_FILE (-e SIGMAD_TOKEN_FILE=/run/secrets/sigmad_token), which
# the daemon and the health check's sigmactl both read. (A --token-file
# argument reaches the daemon only: the health check would fail.)
# The daemon runs as uid:gid 10001:10001; a bind-mounted /data must be
# writable by it (chown -R 10001:10001 DIR; the daemon's error says so), or
# run it as the directory's owner (--user UID:GID); a named volume works as
# it is.
# With TLS (--tls-cert and --tls-key after the image's name, the files
# mounted), set SIGMAD_TLS=1 and SIGMAD_TLS_CA for the health check's
# sigmactl, and let the certificate name IP:127.0.0.1 (docker/compose.tls.yaml).
HEALTHCHECK --interval=10s --timeout=3s --retries=3 \
  CMD ["sigmactl", "ping", "--addr", "127.0.0.1:7474"]
ENTRYPOINT ["sigmad", "--listen", "0.0.0.0:7474", "--data-dir", "/data"]
