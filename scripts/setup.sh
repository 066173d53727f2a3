#!/usr/bin/env bash
# Installs every Debian 12 package the project needs, only when something is missing.
# Safe to run repeatedly; needs root (or sudo) on a fresh machine.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git curl
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev prometheus-cpp-dev libsqlite3-dev sqlite3 libsqlitecpp-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev coinor-libipopt-dev liblapack-dev libblas-dev prometheus
  clang-format clang-tidy clang libclang-rt-14-dev python3-matplotlib openssl
  slurmctld slurmd slurm-client munge python3-kubernetes python3-yaml libcurl4-openssl-dev
  python3-grpcio python3-protobuf chromium podman runc debootstrap
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
