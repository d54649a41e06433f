#!/usr/bin/env bash
# The container image, built and run the ways the README says (issue 15):
#   1. sets up what the machine lacks: Debian's docker.io, debootstrap,
#      docker-compose and jq; a dockerd if none answers (overlay2 where the
#      kernel mounts overlayfs, else vfs); the base images
#      debian:bookworm and debian:bookworm-slim, made from Debian's packages
#      with debootstrap, if they are missing;
#   2. builds docker/Dockerfile once from a clean `git archive HEAD`, then
#      again from the same files as a tree with .git, a configured build/,
#      out/ and the like in it, which must give the very same image, every
#      layer a cache hit (.dockerignore leaves out all that git archive has
#      not: defect 1);
#   3. checks the image: size, no build tools, every library found,
#      `--version`, uid 10001, `sigmactl import plaza` on the installed
#      data (/usr/local/share/sigmad/data);
#   4. runs it: the token from the environment and from a secret file
#      (SIGMAD_TOKEN_FILE, both healthy), no token (refused), a bind mount
#      owned by root (exits, saying which chown fixes it), the same chowned,
#      one run --user its owner, a named volume; stream + learn from the host
#      through a port published on 127.0.0.1 only; `docker kill`, restart:
#      the sessions, the job and its model are back; `docker stop`: exit 0;
#      `docker-compose up` of docker/compose.yaml to the job's success, down.
# Every container, network and volume it makes is named sigmadit<pid>... and
# removed at the end by name; each wait has a time limit. Prints the time
# of each phase and the image size. The image stays tagged sigmad:image-test
# (its layers are the next run's cache); a dockerd it started is stopped.
# Needs root (or sudo). Knobs: SIGMACTL (the host's client; default
# build/bin/sigmactl, else the image's through docker run),
# SIGMAD_DEBIAN_MIRROR, SIGMAD_IMAGE_BUILD_TIMEOUT (seconds, default 2400),
# SIGMAD_DOCKER_STORAGE_DRIVER (for a dockerd started here),
# SIGMAD_IMAGE_TEST_REV (what to archive, default HEAD; any tree-ish, e.g. a
# tree of uncommitted files made with a temporary GIT_INDEX_FILE).
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
umask 022

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    exec sudo --preserve-env=SIGMACTL,SIGMAD_DEBIAN_MIRROR,SIGMAD_IMAGE_BUILD_TIMEOUT,SIGMAD_IMAGE_TEST_REV,SIGMAD_DOCKER_STORAGE_DRIVER \
      bash "$repo/scripts/image_test.sh" "$@"
  fi
  echo "image_test: needs root (apt-get, dockerd, docker) and there is no sudo" >&2
  exit 1
fi

unset SIGMAD_TOKEN SIGMAD_TOKEN_FILE SIGMAD_ADDR
image=sigmad:image-test
prefix=sigmadit$$
build_timeout=${SIGMAD_IMAGE_BUILD_TIMEOUT:-2400}
work=$(mktemp -d /tmp/sigmad-image-test.XXXXXX)
started=$(date +%s%N)
phase_started=$started
phase_times=()
passed=0
containers=()
volumes=()
networks=()
compose_up=0
dockerd_pid=

say() { echo "image_test: $*"; }
git() { command git -c safe.directory="$repo" "$@"; } # run through sudo
fail() {
  echo "image_test: FAIL: $*" >&2
  echo "image_test: $passed passed, 1 failed" >&2
  exit 1
}
seconds_since() { # ns → seconds with one decimal
  local ns=$(($(date +%s%N) - $1))
  printf '%d.%d' $((ns / 1000000000)) $((ns / 100000000 % 10))
}
phase_done() {
  local s
  s=$(seconds_since "$phase_started")
  phase_times+=("$(printf '%-48s %7s s' "$1" "$s")")
  say "-- $1: $s s"
  passed=$((passed + 1))
  phase_started=$(date +%s%N)
}
# Every docker call is bounded (a build has its own, longer, limit).
dk() { timeout 180 docker "$@"; }

cleanup() {
  local rc=$? left
  set +e
  trap - EXIT INT TERM
  if docker info >/dev/null 2>&1; then
    if [ "$compose_up" = 1 ]; then
      timeout 120 docker-compose -p "$prefix" -f docker/compose.yaml down -v \
        --remove-orphans >"$work/compose-down.log" 2>&1
    fi
    for c in "${containers[@]}"; do
      timeout 60 docker rm -f -v "$c" >/dev/null 2>&1
    done
    for v in "${volumes[@]}"; do
      timeout 60 docker volume rm "$v" >/dev/null 2>&1
    done
    for n in "${networks[@]}"; do
      timeout 60 docker network rm "$n" >/dev/null 2>&1
    done
    left=$( (docker ps -a --format '{{.Names}}'
      docker volume ls --format '{{.Name}}'
      docker network ls --format '{{.Name}}') | grep "^$prefix" | tr '\n' ' ')
    if [ -n "$left" ]; then
      echo "image_test: FAIL: left behind: $left" >&2
      rc=1
    fi
  fi
  if [ -n "$dockerd_pid" ]; then
    kill "$dockerd_pid" 2>/dev/null
    for _ in $(seq 60); do kill -0 "$dockerd_pid" 2>/dev/null || break; sleep 0.5; done
  fi
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# ---- 1. what the machine lacks ---------------------------------------------
missing=()
for p in docker.io debootstrap docker-compose jq; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  timeout 600 apt-get update -q >"$work/apt.log" 2>&1 ||
    { tail -20 "$work/apt.log" >&2; fail "apt-get update"; }
  timeout 900 apt-get install -y -q --no-install-recommends "${missing[@]}" \
    >>"$work/apt.log" 2>&1 ||
    { tail -20 "$work/apt.log" >&2; fail "apt-get install ${missing[*]}"; }
fi

# A dockerd of our own if none answers. overlay2 where this kernel mounts
# overlayfs on the data root's file system (each layer then costs nothing),
# else vfs (a full copy per layer and per container: minutes more a build).
start_dockerd() { # DRIVER
  local log=/var/log/sigmad-image-test-dockerd.log
  say "starting dockerd --storage-driver=$1 (log $log)"
  setsid dockerd --storage-driver="$1" >"$log" 2>&1 &
  dockerd_pid=$!
  for _ in $(seq 120); do
    timeout 5 docker info >/dev/null 2>&1 && return 0
    kill -0 "$dockerd_pid" 2>/dev/null || break
    sleep 0.5
  done
  tail -5 "$log" >&2
  kill "$dockerd_pid" 2>/dev/null
  wait "$dockerd_pid" 2>/dev/null
  dockerd_pid=
  return 1
}
if ! timeout 20 docker info >/dev/null 2>&1; then
  driver=${SIGMAD_DOCKER_STORAGE_DRIVER:-}
  if [ -z "$driver" ]; then
    driver=vfs
    o=/var/lib/docker/sigmad-overlay-probe
    rm -rf "$o"
    mkdir -p "$o/l" "$o/u" "$o/w" "$o/m"
    if mount -t overlay overlay -o "lowerdir=$o/l,upperdir=$o/u,workdir=$o/w" "$o/m" 2>/dev/null; then
      umount "$o/m"
      driver=overlay2
    fi
    rm -rf "$o"
  fi
  start_dockerd "$driver" || { [ "$driver" != vfs ] && start_dockerd vfs; } ||
    fail "dockerd did not answer in 60 s"
fi
say "docker: engine $(docker version -f '{{.Server.Version}}'), storage $(docker info -f '{{.Driver}}')"

# The Debian mirror apt uses here: SIGMAD_DEBIAN_MIRROR, else the source apt
# itself is configured with for bookworm (apt-get indextargets reads every
# sources.list and .sources file, in either format); none: the script stops.
apt_source() {  # apt_source CODENAME: that suite's repository URI, or nothing
  apt-get indextargets --format '$(CODENAME) $(TARGET_OF) $(REPO_URI)' \
    2>/dev/null | awk -v c="$1" '$1 == c && $2 == "deb" {sub("/$", "", $3); print $3; exit}'
}
debian_mirror() {
  if [ -n "${SIGMAD_DEBIAN_MIRROR:-}" ]; then echo "$SIGMAD_DEBIAN_MIRROR"; return; fi
  apt_source bookworm
}
security_mirror() {
  apt_source bookworm-security
}

# The base images, as Debian's own are made: a minbase debootstrap, with the
# apt sources and clean-up settings of the official images; -slim also
# without documentation, manual pages and translations (and dpkg told to
# leave them out of later installs).
if ! dk image inspect debian:bookworm >/dev/null 2>&1 ||
   ! dk image inspect debian:bookworm-slim >/dev/null 2>&1; then
  mirror=$(debian_mirror)
  [ -n "$mirror" ] || fail "no Debian bookworm source in apt's configuration" \
    "(apt-get indextargets lists none): add one, or set SIGMAD_DEBIAN_MIRROR" \
    "to a Debian mirror's URL"
  security=$(security_mirror)
  say "making debian:bookworm and debian:bookworm-slim with debootstrap from $mirror"
  rootfs=$work/rootfs
  timeout 1200 debootstrap --variant=minbase bookworm "$rootfs" "$mirror" \
    >"$work/debootstrap.log" 2>&1 ||
    { tail -20 "$work/debootstrap.log" >&2; fail "debootstrap"; }
  rm -f "$rootfs/etc/apt/sources.list"
  {
    printf 'Types: deb\nURIs: %s\nSuites: bookworm bookworm-updates\nComponents: main\n' "$mirror"
    printf 'Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg\n'
    if [ -n "$security" ]; then
      printf '\nTypes: deb\nURIs: %s\nSuites: bookworm-security\nComponents: main\n' "$security"
      printf 'Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg\n'
    fi
  } >"$rootfs/etc/apt/sources.list.d/debian.sources"
  cat >"$rootfs/etc/apt/apt.conf.d/docker-clean" <<'EOF'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
EOF
  echo 'Acquire::Languages "none";' >"$rootfs/etc/apt/apt.conf.d/docker-no-languages"
  rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/cache/apt/*.bin \
    "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/log/* "$rootfs"/tmp/* \
    "$rootfs"/root/.cache
  tar -C "$rootfs" -c . | dk import -c 'CMD ["bash"]' - debian:bookworm >/dev/null
  cat >"$rootfs/etc/dpkg/dpkg.cfg.d/docker" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
EOF
  find "$rootfs/usr/share/doc" -mindepth 1 -not -type d -not -name copyright -delete
  find "$rootfs/usr/share/doc" -mindepth 1 -type d -empty -delete
  rm -rf "$rootfs"/usr/share/man/* "$rootfs"/usr/share/info/* "$rootfs"/usr/share/lintian/*
  find "$rootfs/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias \
    -exec rm -rf {} +
  tar -C "$rootfs" -c . | dk import -c 'CMD ["bash"]' - debian:bookworm-slim >/dev/null
  rm -rf "$rootfs"
fi
phase_done "setup (packages, dockerd, base)"

# ---- 2. build: clean HEAD, then a built tree -------------------------------
build() { # LOG IIDFILE DOCKERFILE all-cached(0|1) docker-build-args...
  local log=$1 iid=$2 dockerfile=$3 cached=$4
  shift 4
  # The classic builder (the engine's own, no buildx needed); each line
  # timestamped, in seconds since the build began. A build that must be all
  # cache hits stops at the first step that runs (leaving the loop ends the
  # client, which cancels the build).
  DOCKER_BUILDKIT=0 timeout "$build_timeout" docker build --network host \
    -f "$dockerfile" -t "$image" --iidfile "$iid" "$@" 2>&1 |
    { local t0=$SECONDS; while IFS= read -r line; do
        printf '%4d %s\n' $((SECONDS - t0)) "$line"
        if [ "$cached" = 1 ] && [[ $line == *"---> Running in"* ]]; then
          echo "a step ran: not a cache hit"; break
        fi; done; } >"$log"
  return "${PIPESTATUS[0]}"
}
rev=${SIGMAD_IMAGE_TEST_REV:-HEAD}
head=$(git rev-parse "$rev^{tree}")
say "building $image from git archive $rev (tree $head)"
git -c tar.umask=0022 archive --format=tar "$head" >"$work/head.tar"
build "$work/build-clean.log" "$work/iid-clean" docker/Dockerfile 0 - <"$work/head.tar" ||
  { tail -40 "$work/build-clean.log" >&2; fail "docker build from git archive $rev"; }
phase_done "image build (git archive ${rev:0:12})"

# The same files as a tree the README's quick start leaves them: with .git,
# a configured build/ (a CMakeCache.txt made elsewhere: sent in, it breaks
# the image's configure), out/, a data directory, an editor's swap file.
dirty=$work/tree
mkdir -p "$dirty"
tar -x -C "$dirty" -f "$work/head.tar"
rm -f "$work/head.tar"
if grep -i "useradd.*warn" "$work/build-clean.log"; then fail "useradd warns"; fi
git clone -q --bare --shared "$repo" "$dirty/.git"
mkdir -p "$dirty/build/bin" "$dirty/build-fuzz" "$dirty/out" "$dirty/sigmad-data/sessions"
if [ -f build/CMakeCache.txt ]; then
  cp build/CMakeCache.txt "$dirty/build/"
else
  printf 'CMAKE_CACHEFILE_DIR:INTERNAL=/elsewhere/build\nCMAKE_HOME_DIRECTORY:INTERNAL=/elsewhere\n' \
    >"$dirty/build/CMakeCache.txt"
fi
if [ -x build/bin/sigmad ]; then cp build/bin/sigmad "$dirty/build/bin/"; fi
echo '{}' >"$dirty/out/model.json"
echo x >"$dirty/sigmad-data/sessions/s-1.log"
echo x >"$dirty/.README.md.swp"
# (-f inside the context: one from elsewhere is sent under a new name, listed
# in a changed .dockerignore, and COPY . . then misses the cache.)
build "$work/build-tree.log" "$work/iid-tree" "$dirty/docker/Dockerfile" 1 "$dirty" ||
  { grep -B3 -A12 "Step .*COPY \. \." "$work/build-tree.log" | cut -c1-200 >&2
    fail "defect 1: the built tree missed the cache or did not build" \
      "(.dockerignore lets in what git archive has not)"; }
if [ "$(cat "$work/iid-tree")" != "$(cat "$work/iid-clean")" ]; then
  grep -v "Using cache" "$work/build-tree.log" | grep -A3 " Step [0-9]*/" | head -40 >&2
  fail "defect 1: the built tree gives another image than git archive ${rev:0:12}" \
    "(a layer missed the cache: .dockerignore lets in what git archive has not)"
fi
rm -rf "$dirty"
phase_done "image build (built tree, all cached)"

# The steps of a build log and how long each took (seconds).
step_times() {
  awk '$2 == "Step" { if (name != "") printf "  %4d s  %s\n", $1 - t, name
                      t = $1; name = substr($0, index($0, "Step")) }
       END { if (name != "") printf "  %4d s  %s\n", $1 - t, name }' "$1" |
    cut -c1-110
}

# ---- 3. the image ------------------------------------------------------------
mb() { awk -v b="$1" 'BEGIN { printf "%.1f MB", b / 1e6 }'; }
size=$(dk image inspect -f '{{.Size}}' "$image")
base_size=$(dk image inspect -f '{{.Size}}' debian:bookworm-slim)
say "image $image: $(mb "$size") (base debian:bookworm-slim $(mb "$base_size"), added $(mb $((size - base_size))))"
say "its layers (the last one is the base):"
dk history --format '{{.Size}}\t{{.CreatedBy}}' "$image" | awk '$1 != "0B"' | cut -c1-100 |
  sed 's/^/  /'
# In one container: no build tools, every library found, the packages added,
# the binaries, the user.
checks=$(dk run --rm --name "$prefix-check" --entrypoint /bin/sh "$image" -c '
  for t in gcc cc g++ c++ cpp clang cmake make ninja ld as strip; do
    command -v "$t" >/dev/null && echo "build tool: $t"
  done
  dpkg-query -W -f "\${Package}\n" | grep -- "-dev$" | sed "s/^/dev package: /"
  ldd /usr/local/bin/sigmad /usr/local/bin/sigmactl | grep "not found" | sed "s/^/library /"
  echo "uid $(id -u) gid $(id -g)"
  ls -l /usr/local/bin | awk "NR > 1 { printf \"binary %s %.1f MB\n\", \$9, \$5 / 1e6 }"
  cd /tmp && sigmactl import plaza --name plaza2 --window 1000 --json \
    --out /tmp/p2.json 2>&1 | sed "s/^/installed data: /"
  echo "packages $(dpkg-query -W -f "\${Package}\n" | wc -l) in all; the packages of its libraries, KB installed:"
  dpkg-query -W -f "\${Installed-Size} \${Package}\n" \
    $(cat /usr/local/share/sigmad/runtime-packages) | sort -rn | tr "\n" " "; echo') ||
  fail "the check container did not run"
echo "$checks" | sed 's/^/  /'
if echo "$checks" | grep -E "^(build tool|dev package|library)"; then
  fail "the runtime stage has build tools, -dev packages or misses a library"
fi
echo "$checks" | grep -q "^uid 10001 gid 10001$" || fail "the image does not run as 10001:10001"
echo "$checks" | grep -q '^installed data: .*"windows":4' ||
  fail "sigmactl import plaza in the image did not read /usr/local/share/sigmad/data"
version=$(dk run --rm --name "$prefix-version" "$image" --version) ||
  fail "docker run IMAGE --version"
case $version in "sigmad "[0-9]*) say "docker run IMAGE --version: $version" ;;
  *) fail "--version printed: $version" ;; esac
phase_done "image checks"

# ---- 4. running it -----------------------------------------------------------
token=$(od -An -N16 -tx1 /dev/urandom | tr -d ' \n')
printf '%s\n' "$token" >"$work/token"
chown 10001:10001 "$work/token"
chmod 0400 "$work/token"
mkdir -p "$work/rootdata" "$work/userdata" "$work/ownerdata" "$work/data"
chown 10001:10001 "$work/userdata"
chown 4242:4242 "$work/ownerdata"
volume=$prefix-data
volumes+=("$volume")
dk volume create "$volume" >/dev/null

# Started together, each waited for below. The health check's interval is
# shortened to 2 s here (the image's 10 s is kept by compose below); its
# command is the image's.
run() { # NAME docker-run-args... (detached, published on 127.0.0.1 only)
  local name=$1
  shift
  containers+=("$name")
  dk run -d --name "$name" --health-interval 2s -p 127.0.0.1::7474 "$@" >/dev/null ||
    fail "docker run $name"
}
run "$prefix-env" -e SIGMAD_TOKEN="$token" -v "$volume:/data" "$image"
run "$prefix-secret" -e SIGMAD_TOKEN_FILE=/run/secrets/sigmad_token \
  -v "$work/token:/run/secrets/sigmad_token:ro" "$image"
run "$prefix-notoken" "$image"
run "$prefix-rootbind" -e SIGMAD_TOKEN="$token" -v "$work/rootdata:/data" "$image"
run "$prefix-bind" -e SIGMAD_TOKEN="$token" -v "$work/userdata:/data" "$image"
run "$prefix-owner" -e SIGMAD_TOKEN="$token" --user 4242:4242 \
  -v "$work/ownerdata:/data" "$image"

state() { docker inspect -f '{{.State.Status}} {{if .State.Health}}{{.State.Health.Status}}{{end}}' "$1" 2>/dev/null; }
wait_healthy() { # NAME WHAT: healthy within 60 s
  local s deadline=$((SECONDS + 60))
  while [ $SECONDS -lt $deadline ]; do
    s=$(state "$1")
    case $s in
      "running healthy") return 0 ;;
      exited* | dead* | *unhealthy)
        dk logs "$1" 2>&1 | tail -20 >&2
        fail "$2: $1 is $s" ;;
    esac
    sleep 0.5
  done
  dk inspect -f '{{json .State.Health}}' "$1" >&2
  fail "$2: $1 not healthy in 60 s (state: $s)"
}
wait_exit() { # NAME: exits within 30 s; prints its exit code
  local deadline=$((SECONDS + 30))
  while [ $SECONDS -lt $deadline ]; do
    case $(state "$1") in exited*) docker inspect -f '{{.State.ExitCode}}' "$1"; return 0 ;; esac
    sleep 0.3
  done
  fail "$1 still runs after 30 s"
}
port_of() { dk port "$1" 7474/tcp | head -n 1; }

wait_healthy "$prefix-env" "token from SIGMAD_TOKEN, named volume"
wait_healthy "$prefix-secret" "defect 2: token from SIGMAD_TOKEN_FILE (the health check must read it)"
wait_healthy "$prefix-bind" "bind mount owned by 10001"
wait_healthy "$prefix-owner" "bind mount owned by 4242, --user 4242:4242"
for c in env secret bind owner; do
  p=$(port_of "$prefix-$c")
  case $p in 127.0.0.1:*) ;; *) fail "$prefix-$c is published on $p, not 127.0.0.1 only" ;; esac
done
code=$(wait_exit "$prefix-notoken")
[ "$code" != 0 ] || fail "without a token the daemon must refuse 0.0.0.0, it exited 0"
dk logs "$prefix-notoken" 2>&1 | grep -q "without a token" ||
  fail "without a token: the daemon's message does not say so: $(dk logs "$prefix-notoken" 2>&1)"
code=$(wait_exit "$prefix-rootbind")
msg=$(dk logs "$prefix-rootbind" 2>&1)
[ "$code" != 0 ] || fail "defect 3: a root-owned bind mount: exit 0"
echo "$msg" | grep -q "chown -R 10001:10001" ||
  fail "defect 3: a root-owned bind mount: the error does not say chown -R 10001:10001: $msg"
say "root-owned bind mount: exit $code:"
echo "$msg" | tail -n 1 | fold -w 100 | sed 's/^/  /'

[ "$(stat -c %u "$work/userdata/sessions" 2>/dev/null)" = 10001 ] ||
  fail "the chowned bind mount has no sessions/ owned by 10001: $(ls -la "$work/userdata")"
[ "$(stat -c %u "$work/ownerdata/sessions" 2>/dev/null)" = 4242 ] ||
  fail "--user 4242: no sessions/ owned by 4242: $(ls -la "$work/ownerdata")"
phase_done "6 containers up (healthy or refused)"

# sigmactl from the host: build/bin/sigmactl (or SIGMACTL), else the image's.
sigmactl=${SIGMACTL:-$repo/build/bin/sigmactl}
if [ -x "$sigmactl" ] && timeout 10 "$sigmactl" --version >/dev/null 2>&1; then
  say "client: $sigmactl ($("$sigmactl" --version))"
  ctl() { (cd "$work/data" && timeout 300 "$sigmactl" "$@"); }
else
  say "client: sigmactl of the image, docker run --network host"
  ctl_n=0
  ctl() {
    ctl_n=$((ctl_n + 1))
    containers+=("$prefix-ctl$ctl_n")
    timeout 300 docker run --rm --name "$prefix-ctl$ctl_n" --network host --user 0:0 \
      -e SIGMAD_TOKEN -e SIGMAD_ADDR -v "$work/data:/w" -w /w \
      --entrypoint sigmactl "$image" "$@"
  }
fi

# The secret-file daemon enforces its token.
export SIGMAD_ADDR SIGMAD_TOKEN
SIGMAD_ADDR=$(port_of "$prefix-secret")
SIGMAD_TOKEN=$token
ctl ping >/dev/null || fail "ping with the secret file's token"
SIGMAD_TOKEN=wrong
ctl ping --timeout 5 >"$work/ping.log" 2>&1 &&
  fail "defect 2: the daemon given SIGMAD_TOKEN_FILE takes a wrong token"
say "a wrong token: $(tail -n 1 "$work/ping.log" | cut -c1-100)"
(unset SIGMAD_TOKEN; ctl ping --timeout 5 >"$work/ping.log" 2>&1) &&
  fail "the daemon given SIGMAD_TOKEN_FILE takes no token"
say "no token: $(tail -n 1 "$work/ping.log" | cut -c1-100)"
phase_done "token enforced"

# Under a container's memory limit --max-memory-bytes defaults to half of the
# cgroup's (issue 16), so that a request past it is refused with -32004, not
# OOM-killed. Checked where dockerd can limit memory.
if [ "$(docker info --format '{{.MemoryLimit}}' 2>/dev/null)" = true ]; then
  run "$prefix-mem" -e SIGMAD_TOKEN="$token" --memory 256m "$image"
  wait_healthy "$prefix-mem" "--memory 256m"
  limits=$(SIGMAD_ADDR=$(port_of "$prefix-mem") SIGMAD_TOKEN=$token ctl ping --json) ||
    fail "ping the daemon run with --memory 256m"
  echo "$limits" | grep -q '"max_memory_bytes":134217728[,}]' ||
    fail "--memory 256m: max_memory_bytes is not half of it: $limits"
  say "--memory 256m: the daemon's max_memory_bytes is 134217728, half of it"
else
  say "dockerd here cannot limit memory: the --memory check is skipped"
fi

# Stream and learn through the env daemon's published port.
SIGMAD_TOKEN=$token
SIGMAD_ADDR=$(port_of "$prefix-env")
ctl generate --preset d1 -n 3 -t 60 --seed 1 --out train.json >/dev/null || fail "generate"
ctl generate --preset d1 -n 3 -t 60 --seed 2 --out test.json >/dev/null || fail "generate"
ctl stream train.json --tag train >/dev/null || fail "stream train.json"
ctl stream test.json --tag test >/dev/null || fail "stream test.json"
ctl learn --train-tag train --test-tag test --method fd --iterations 5 --follow \
  --out model.json >"$work/learn.log" 2>&1 ||
  { cat "$work/learn.log" >&2; fail "learn --follow through the published port"; }
tail -n 3 "$work/learn.log" | sed 's/^/  /'
[ -s "$work/data/model.json" ] || fail "learn wrote no model.json"
ctl sessions --json >"$work/sessions.before" || fail "sessions"
ctl jobs --json >"$work/jobs.before" || fail "jobs"
ctl model --job latest --json >"$work/model.before" || fail "model --job latest"
phase_done "stream + learn from the host"

# docker kill, restart: the sessions, the job and its model are back.
dk kill "$prefix-env" >/dev/null || fail "docker kill"
[ "$(wait_exit "$prefix-env")" != 0 ] || fail "after docker kill the exit code is 0?"
dk start "$prefix-env" >/dev/null || fail "docker start after kill"
wait_healthy "$prefix-env" "restart after docker kill"
SIGMAD_ADDR=$(port_of "$prefix-env")
ctl sessions --json >"$work/sessions.after" || fail "sessions after the restart"
ctl jobs --json >"$work/jobs.after" || fail "jobs after the restart"
ctl model --job latest --json >"$work/model.after" || fail "model after the restart"
for what in sessions jobs model; do
  diff <(jq -S . "$work/$what.before") <(jq -S . "$work/$what.after") >"$work/$what.diff" ||
    { cat "$work/$what.diff" >&2; fail "after docker kill and restart the $what differ"; }
done
say "after kill + restart: $(jq '.sessions | length' "$work/sessions.after") sessions, $(jq '.jobs | length' "$work/jobs.after") job(s), the same model"
phase_done "docker kill, restart, recovered"

# docker stop: SIGTERM to sigmad, which exits 0 (within the 10 s grace).
t=$(date +%s%N)
dk stop "$prefix-env" >/dev/null || fail "docker stop"
stop_s=$(seconds_since "$t")
code=$(docker inspect -f '{{.State.ExitCode}}' "$prefix-env")
[ "$code" = 0 ] || { dk logs "$prefix-env" 2>&1 | tail >&2; fail "docker stop: exit code $code"; }
say "docker stop: exit 0 in $stop_s s"
dk stop "$prefix-secret" "$prefix-bind" "$prefix-owner" >/dev/null || fail "docker stop"
for c in secret bind owner; do
  code=$(docker inspect -f '{{.State.ExitCode}}' "$prefix-$c")
  [ "$code" = 0 ] || fail "docker stop $prefix-$c: exit code $code"
done
phase_done "docker stop (4 daemons)"

# docker-compose up: the daemon, healthy (the image's own 10 s check), then
# the learning job, to its success; then down with the volume.
compose_port=
for _ in $(seq 50); do
  p=$((20000 + RANDOM % 20000))
  if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then compose_port=$p; break; fi
done
[ -n "$compose_port" ] || fail "no free port for compose"
containers+=("${prefix}_sigmad_1" "${prefix}_learn_1")
volumes+=("${prefix}_sigmad-data")
networks+=("${prefix}_default")
compose_up=1
SIGMAD_IMAGE=$image SIGMAD_PORT=$compose_port SIGMAD_TOKEN=$token \
  timeout 600 docker-compose -p "$prefix" -f docker/compose.yaml up --no-build \
  --no-color --exit-code-from learn >"$work/compose.log" 2>&1 ||
  { tail -40 "$work/compose.log" >&2; fail "docker-compose up: the learning job did not succeed"; }
grep -E "learn_1 .*(sigmas|rmse)" "$work/compose.log" | cut -c1-120 | sed 's/^/  /'
timeout 120 docker-compose -p "$prefix" -f docker/compose.yaml down -v --remove-orphans \
  >"$work/compose-down.log" 2>&1 || { cat "$work/compose-down.log" >&2; fail "docker-compose down"; }
compose_up=0
phase_done "docker-compose up to the job's success, down"

say "build steps (clean build):"
step_times "$work/build-clean.log" | awk '$1 >= 2'
say "image $image: $(mb "$size")"
say "phases:"
printf '  %s\n' "${phase_times[@]}"
say "total $(seconds_since "$started") s"
echo "image_test: $passed passed, 0 failed"
