#!/usr/bin/env bash
# What TLS costs (docs/security.md "TLS"): `sigmactl load` against two
# daemons started with the same flags, one plain and one with
# --tls-cert/--tls-key, runs alternated (plain, TLS, plain, ...), medians of
# requests/s, p99 latency and the daemon's and sigmactl's CPU per request. A benchmark, not
# a test: on a shared machine the runs vary, hence the medians.
#
#   scripts/tls_load.sh [--bin DIR] [--repeats 3] [LOAD FLAGS...]
#
# LOAD FLAGS default to --sessions 64 --steps 300 (sigmactl load's
# defaults otherwise: 8 connections x 8 in flight). The throwaway CA and
# certificate are made with openssl in a temporary directory, removed after.
set -euo pipefail

bin=build/bin
repeats=3
load=()
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    *) load+=("$1"); shift ;;
  esac
done
[ ${#load[@]} -gt 0 ] || load=(--sessions 64 --steps 300)

work=$(mktemp -d)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

ec=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
openssl req -x509 "${ec[@]}" -days 1 -subj /CN=sigmad-load-ca \
  -keyout "$work/ca.key" -out "$work/ca.crt" 2>/dev/null
openssl req "${ec[@]}" -subj /CN=localhost \
  -addext subjectAltName=DNS:localhost,IP:127.0.0.1 \
  -keyout "$work/server.key" -out "$work/server.csr" 2>/dev/null
openssl x509 -req -in "$work/server.csr" -CA "$work/ca.crt" \
  -CAkey "$work/ca.key" -CAcreateserial -days 1 -copy_extensions copyall \
  -out "$work/server.crt" 2>/dev/null

export SIGMAD_TOKEN=tls-load-token
# The same flags for both daemons; the TLS one adds its certificate.
start() {  # NAME [FLAGS...]
  local name=$1
  shift
  "$bin/sigmad" --listen 127.0.0.1:0 --port-file "$work/$name.port" \
    --in-memory --log-level warn "$@" &
  pids+=($!)
  for _ in $(seq 100); do
    [ -s "$work/$name.port" ] && return
    sleep 0.1
  done
  echo "tls_load: the $name daemon did not start" >&2
  exit 1
}
start plain
start tls --tls-cert "$work/server.crt" --tls-key "$work/server.key"

run() {  # NAME [FLAGS...]
  local name=$1
  shift
  "$bin/sigmactl" load --addr "127.0.0.1:$(cat "$work/$name.port")" "$@" \
    "${load[@]}" --format json | tail -1 >> "$work/$name.jsonl"
}
for _ in $(seq "$repeats"); do
  run plain
  run tls --tls --tls-ca "$work/ca.crt"
done

python3 - "$work" <<'EOF'
import json, statistics, sys
work = sys.argv[1]
print("%-6s %5s %12s %9s %22s %22s" % (
    "", "runs", "requests/s", "p99 ms", "daemon cpu us/request",
    "client cpu us/request"))
for name in ("plain", "tls"):
    runs = [json.loads(line) for line in open("%s/%s.jsonl" % (work, name))]
    errors = sum(r["errors"] for r in runs)
    if errors:
        sys.exit("tls_load: %d requests failed against the %s daemon" %
                 (errors, name))
    median = lambda f: statistics.median(f(r) for r in runs)
    print("%-6s %5d %12.0f %9.2f %22.1f %22.1f" % (
        name, len(runs), median(lambda r: r["requests_per_s"]),
        median(lambda r: r["latency_ms"]["p99"]),
        median(lambda r: r["server_cpu_us_per_request"] or 0.0),
        median(lambda r: r["client_cpu_us_per_request"])))
EOF
