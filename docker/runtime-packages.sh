#!/bin/sh
# Prints, one a line, the Debian packages that hold the shared libraries the
# given binaries load (ldd), so that the runtime stage installs exactly those
# and a library added to the build needs no edit here. Fails if a library is
# missing or no package owns it. Runs in the Dockerfile's build stage.
set -eu
[ $# -gt 0 ] || { echo "usage: runtime-packages.sh BINARY..." >&2; exit 2; }
out=$(ldd "$@")
libs=$(echo "$out" | awk '
  /not found/ { print "MISSING " $1; next }
  $2 == "=>" && $3 ~ /^\// { print $3 }' | sort -u)
packages=
for lib in $libs; do
  case $lib in MISSING) echo "runtime-packages: a library is not found" >&2; exit 1 ;; esac
  # dpkg knows a file by the path its package ships it at: /lib/... or
  # /usr/lib/... (merged /usr) or, behind an alternatives link, the target.
  owner=$(dpkg-query -S "$lib" 2>/dev/null ||
          dpkg-query -S "$(readlink -f "$lib")" 2>/dev/null ||
          dpkg-query -S "/usr$lib" 2>/dev/null) || {
    echo "runtime-packages: no package owns $lib" >&2
    exit 1
  }
  packages="$packages ${owner%%:*}"
done
printf '%s\n' $packages | sort -u
