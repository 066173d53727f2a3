#!/bin/sh
# Prints the Debian packages that own the shared libraries the given executables load, one per
# line: the runtime stage of Containerfile installs exactly these. dpkg knows a library by its
# /usr path or its /lib one (merged /usr), whichever its package lists; one no package owns is an error.
#   usage: runtime-packages.sh EXECUTABLE...
set -eu
for lib in $(ldd "$@" | awk '/=> \// {print $3}' | sort -u); do
  real=$(readlink -f "$lib")  # an alternative (libblas.so.3) is a link to its provider's file
  dpkg -S "$lib" 2>/dev/null || dpkg -S "/usr$lib" 2>/dev/null || dpkg -S "${lib#/usr}" 2>/dev/null ||
    dpkg -S "$real" 2>/dev/null || dpkg -S "/usr$real" 2>/dev/null || {
    echo "runtime-packages.sh: no Debian package owns $lib" >&2
    exit 1
  }
done > /tmp/owners.txt
cut -d: -f1 /tmp/owners.txt | sort -u
