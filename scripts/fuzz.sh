#!/usr/bin/env bash
# Fuzzes the daemon's frame -> parse -> dispatch path (tests/fuzz/README.md):
# builds tests/fuzz's libFuzzer target with clang into build-fuzz/, writes
# the seed corpus (the requests of proto-json/PROTOCOL.md and hostile
# frames) and fuzzes for SECONDS (default 60) in JOBS processes (default 1).
#   bash scripts/fuzz.sh [SECONDS [JOBS]]
# SIGMAD_FUZZ_TARGET=fuzz_parse fuzzes the parsers without the service
# (many times faster); SIGMAD_FUZZ_MAX_LEN bounds an input (default 8192).
# Prints the executions and the coverage; exits non-zero on a crash, a hang
# (over 10 s on one input), a leak or running out of memory, after printing
# the report. The input is then in build-fuzz/artifacts/. Inputs that found
# new coverage are kept in build-fuzz/corpus/found/ for the next run.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=${1:-60}
jobs=${2:-1}
target=${SIGMAD_FUZZ_TARGET:-fuzz_dispatch}
max_len=${SIGMAD_FUZZ_MAX_LEN:-8192}
case "$target" in
  fuzz_dispatch|fuzz_parse) ;;
  *) echo "SIGMAD_FUZZ_TARGET: fuzz_dispatch or fuzz_parse" >&2; exit 2 ;;
esac
case "$seconds$jobs" in
  *[!0-9]*) echo "usage: $0 [SECONDS [JOBS]]" >&2; exit 2 ;;
esac

build=$root/build-fuzz
logs=$build/logs
mkdir -p "$logs"

fail_with_log() {  # message, log file
  echo "fuzz: $1 (log: ${2#"$root"/})" >&2
  tail -n 40 "$2" >&2
  exit 1
}

# --- Build (clang, sanitizers; only the target and what it links).
for tool in clang clang++ cmake; do
  command -v "$tool" >/dev/null 2>&1 ||
    { echo "fuzz: $tool not found; run scripts/setup.sh" >&2; exit 1; }
done
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
if [ ! -f "$build/CMakeCache.txt" ]; then
  # RelWithDebInfo without -DNDEBUG: assertions (Eigen's, nlohmann's) stay.
  CC=clang CXX=clang++ cmake -S . -B "$build" "${generator[@]}" \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g" \
    -DSIGMAD_FUZZ=ON -DSIGMAD_BUILD_TESTS=OFF -DSIGMAD_BUILD_BENCHMARKS=OFF \
    >"$logs/configure.log" 2>&1 ||
    fail_with_log "configuring failed" "$logs/configure.log"
fi
start=$(date +%s)
cmake --build "$build" --target "$target" -j "$(nproc 2>/dev/null || echo 2)" \
  >"$logs/build.log" 2>&1 || fail_with_log "the build failed" "$logs/build.log"
echo "fuzz: built build-fuzz/bin/$target in $(($(date +%s) - start)) s"
fuzzer=$build/bin/$target

# --- Seed corpus: rewritten on every run; nothing is downloaded.
seeds=$build/corpus/seed
found=$build/corpus/found
artifacts=$build/artifacts
rm -rf "$seeds"
mkdir -p "$seeds" "$found" "$artifacts"

# The request lines ("→ {...}") of PROTOCOL.md's code blocks.
requests=$build/corpus/requests.ndjson
awk '/^```/ { in_block = !in_block; next }
     in_block && index($0, "→ ") == 1 { print substr($0, length("→ ") + 1) }' \
  proto-json/PROTOCOL.md >"$requests"
[ -s "$requests" ] || { echo "fuzz: no requests found in PROTOCOL.md" >&2; exit 1; }
n=0
while IFS= read -r line; do
  n=$((n + 1))
  printf '%s\n' "$line" >"$seeds/doc-$n"
done <"$requests"
# All of them on one connection, in order; and with the closes last, so that
# the learning requests find the session.
cp "$requests" "$seeds/doc-all"
{ grep -v '"session.close"' "$requests"; grep '"session.close"' "$requests"; } \
  >"$seeds/doc-close-last"
# As one batch.
{ printf '['; paste -sd, "$requests" | tr -d '\n'; printf ']\n'; } \
  >"$seeds/doc-batch"
# The daemon with a token (leading 'T'): the wrong token, then the right one.
{ printf 'T'; cat "$requests"; } >"$seeds/token-wrong"
{
  printf 'T{"jsonrpc":"2.0","id":0,"method":"hello","params":{"protocol":1,"token":"fuzz-token"}}\n'
  grep -v '"hello"' "$seeds/doc-close-last"
} >"$seeds/token-right"

# A session with ground truth that learning can use, then a short job.
rq() { printf '{"jsonrpc":"2.0","id":%s,"method":"%s","params":%s}\n' "$@"; }
{
  rq 1 session.create '{"name":"a","tags":["train"],"model":{"odom":[0.1,0.1,0.05],"gps":[1,1,0.2],"prior":[0.01,0.01,0.01]}}'
  rq 2 session.update '{"session":"s-1","poses":[{"key":0,"guess":[0,0,0],"gt":[0,0,0]},{"key":1,"gt":[1,0,0.1]},{"key":2,"gt":[2,0.1,0.2]},{"key":3,"gt":[3,0.3,0.3]}],"factors":[{"type":"prior","keys":[0],"z":[0,0,0]},{"type":"odom","keys":[0,1],"z":[1.1,0,0.1]},{"type":"gps","keys":[1],"z":[0.9,0.1,0.1]},{"type":"odom","keys":[1,2],"z":[0.9,0.1,0.1]},{"type":"between","keys":[0,2],"z":[2,0.1,0.2]},{"type":"odom","keys":[2,3],"z":[1,0.2,0.1]},{"type":"gps_xy","keys":[3],"z":[3.1,0.2]}]}'
  rq 3 learn.gradient '{"train":{"sessions":["s-1"]},"model":{"odom":[1,1,1],"gps":[1,1,1],"prior":[1,1,1]},"method":"ift"}'
  rq 4 learn.start '{"train":{"tag":"train"},"method":"ift","optimizer":"adam","iterations":3,"init":{"odom":[1,1,1],"gps":[1,1,1],"prior":[1,1,1]}}'
  rq 5 job.subscribe '{"job":"j-1"}'
  rq 6 job.wait '{"job":"j-1","timeout_s":5}'
  rq 7 model.get '{"job":"j-1"}'
  rq 8 job.list '{}'
  rq 9 session.marginal '{"session":"s-1","key":3}'
  rq 10 session.set_model '{"session":"s-1","model":{"odom":[0.2,0.2,0.1]}}'
  rq 11 job.cancel '{"job":"j-1"}'
  rq 12 server.stats '{}'
} >"$seeds/learn"

# Hostile frames.
nest() { printf "%${1}s" '' | tr ' ' "$2"; }
{ nest 64 '['; nest 64 ']'; echo; } >"$seeds/depth-64"
{ nest 65 '['; nest 65 ']'; echo; } >"$seeds/depth-65"
{ nest 3000 '['; echo; } >"$seeds/depth-3000-open"
{ printf '{"jsonrpc":"2.0","id":1,"method":"hello","params":'
  for _ in $(seq 70); do printf '{"a":'; done
  printf '1'; nest 71 '}'; echo; } >"$seeds/depth-object"
printf '{"jsonrpc":"2.0","id":1,"method":"hel\0lo"}\n' >"$seeds/nul"
printf '{"jsonrpc":"2.0","id":"\xff\xfe","method":"hello"}\n' >"$seeds/utf8-ff"
printf '{"jsonrpc":"2.0","id":1,"method":"session.create","params":{"name":"\xc0\xaf\xed\xa0\x80\xe2\x82","model":{"odom":[1,1,1]}}}\n' \
  >"$seeds/utf8-overlong"
printf '{"jsonrpc":"2.0","id":"\\ud800","method":"hello","params":{"client":"\\udc00\\u0000"}}\n' \
  >"$seeds/utf8-escapes"
{ printf '{"jsonrpc":"2.0","id":1,"method":"hello","params":{"client":"'
  nest 5000 A; printf '"}}\n'; } >"$seeds/oversized"
# Exactly 4096 bytes (the harness's frame limit) before its "\r\n".
prefix='{"jsonrpc":"2.0","id":1,"method":"hello","params":{"client":"'
{ printf '%s' "$prefix"; nest $((4096 - ${#prefix} - 3)) B
  printf '"}}\r\n\r\n\n  \t\n'; rq 2 server.stats '{}'; } >"$seeds/at-limit-crlf"
printf '[]\n[1,"x",null,{}]\n[{"jsonrpc":"2.0","method":"hello"}]\n' >"$seeds/batch-odd"
{ printf '['
  for i in $(seq 65); do printf '{"jsonrpc":"2.0","id":%s,"method":"job.list"},' "$i"; done
  printf '{"jsonrpc":"2.0","id":0,"method":"job.list"}]\n'; } >"$seeds/batch-over"
{
  printf '{"jsonrpc":"2.0","id":1e999,"method":"hello"}\n'
  printf '{"jsonrpc":"2.0","id":-0.0,"method":"hello","extra":1}\n'
  printf '{"jsonrpc":"2.0","id":{"a":1},"method":"hello"}\n'
  printf '{"jsonrpc":"2.0","id":1,"id":2,"method":"hello","params":[]}\n'
  printf '{"jsonrpc":"2.0","method":"session.create","params":{"model":{"odom":[1,1,1]}}}\n'
  rq 18446744073709551616 session.update '{"session":"s-1","poses":[{"key":18446744073709551615}]}'
  rq 3 session.update '{"session":"s-1","poses":[{"key":0,"guess":[1e308,-1e308,1e999]}],"factors":[{"type":"odom","keys":[0,0],"z":[0,0,0],"sigmas":[0,-1,1e-320]}]}'
  rq 4 session.create '{"model":{"gps_xy":[1e-300,1e300]},"smoother":{"relinearize_threshold":-1,"relinearize_skip":-5,"wildfire":1e999}}'
  rq 5 job.wait '{"job":"j-1","timeout_s":-1}'
  rq 6 server.shutdown '{}'
} >"$seeds/numbers"

# --- Fuzz.
rm -f "$logs"/fuzz-*.log "$logs/fuzz.log"
touch "$logs/started"
options=(
  -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len="$max_len"
  -dict="$root/tests/fuzz/sigmad.dict" -artifact_prefix="$artifacts/"
  -print_final_stats=1
)
# Short allocation stacks while fuzzing (faster: the JSON code allocates a
# lot; below 2 frames LeakSanitizer misses leaks); a failing input is run
# again with full stacks below.
own_asan_options=0
if [ -z "${ASAN_OPTIONS+set}" ]; then
  export ASAN_OPTIONS=malloc_context_size=4
  own_asan_options=1
fi
# libFuzzer only adds to found/ (a smaller input that covers the same is
# another file): past 4000 inputs, keep only those that add coverage.
if [ "$(find "$found" -type f | wc -l)" -gt 4000 ]; then
  rm -rf "$found.merge"
  mkdir -p "$found.merge"
  if "$fuzzer" -merge=1 -timeout=10 -rss_limit_mb=4096 -max_len="$max_len" \
      "$found.merge" "$found" >"$logs/merge.log" 2>&1; then
    echo "fuzz: merged build-fuzz/corpus/found/ from $(find "$found" -type f | wc -l) to $(find "$found.merge" -type f | wc -l) inputs"
    rm -rf "$found"
    mv "$found.merge" "$found"
  else
    echo "fuzz: merging found/ failed (${logs#"$root"/}/merge.log); fuzzing on with all of it" >&2
    rm -rf "$found.merge"
  fi
fi
echo "fuzz: fuzzing for $seconds s in $jobs process(es); corpus $(find "$found" -type f | wc -l) found + $(find "$seeds" -type f | wc -l) seeds"
# Inputs that once found a bug, kept in the repository (read, never added to).
regressions=$root/tests/fuzz/regressions
status=0
if [ "$jobs" -le 1 ]; then
  "$fuzzer" "${options[@]}" "$found" "$seeds" "$regressions" >"$logs/fuzz.log" 2>&1 || status=$?
  job_logs=("$logs/fuzz.log")
else
  # libFuzzer writes fuzz-<job>.log into the working directory.
  (cd "$logs" && "$fuzzer" "${options[@]}" -jobs="$jobs" -workers="$jobs" \
    "$found" "$seeds" "$regressions" >"$logs/fuzz.log" 2>&1) || status=$?
  job_logs=("$logs"/fuzz-*.log)
fi

runs=0
rate=0
for log in "${job_logs[@]}"; do
  r=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  s=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  runs=$((runs + ${r:-0}))
  rate=$((rate + ${s:-0}))
  last=$(grep -o 'cov: [0-9]* ft: [0-9]* corp: [^ ]*' "$log" | tail -n 1 || true)
  [ "$jobs" -le 1 ] || echo "fuzz: ${log##*/}: ${r:-0} executions; ${last:-no coverage line}"
done
echo "fuzz: $runs executions, $rate exec/s; ${last:-no coverage line}"

if [ "$status" -ne 0 ]; then
  echo "fuzz: FAILED (exit $status): a crash, hang, leak or OOM" >&2
  report() {  # log file: from the first error line on
    local first
    first=$(grep -n -m 1 -E 'ERROR: |fuzz_(dispatch|parse): |runtime error:|ALARM:|deadly signal|out-of-memory' \
      "$1" | cut -d: -f1 || true)
    [ -n "$first" ] || return 0
    tail -n +"$first" "$1" |
      grep -v -E '^(#[0-9]+[[:space:]]+(NEW|REDUCE|pulse|RELOAD|INITED)|INFO:)' | head -n 120 >&2
  }
  new_artifacts=$(find "$artifacts" -type f -newer "$logs/started" | sort)
  for log in "${job_logs[@]}"; do
    echo "--- ${log#"$root"/}" >&2
    report "$log"
  done
  for artifact in $new_artifacts; do
    echo "--- input: ${artifact#"$root"/} ($(wc -c <"$artifact") bytes)" >&2
    case "${artifact##*/}" in
      crash-* | leak-*)
        if [ "$own_asan_options" -eq 1 ]; then
          # Again, with the allocation stacks.
          env -u ASAN_OPTIONS "$fuzzer" -runs=1 "$artifact" >"$logs/rerun.log" 2>&1 || true
          echo "--- run again with allocation stacks (${logs#"$root"/}/rerun.log):" >&2
          report "$logs/rerun.log"
        fi
        ;;
    esac
  done
  exit "$status"
fi
echo "fuzz: no crash, hang or leak"
