#!/usr/bin/env bash
# The CPU image (deploy/container/Containerfile, target cpu) built with Debian's podman and run:
# the containerised server answers GetCapabilities, flies a track for mppi-sim on this machine
# (lockstep, CPU backend) with the image's primitive database, and serves /metrics.
# The base image is Debian 12 from debootstrap, imported once into podman's storage
# (localhost/mppi-base:bookworm): this project's machines reach Debian's mirror but no image
# registry. On this kind of machine podman runs with runc and cgroupfs, host networking and the
# machine's own process limits (crun cannot set rlimits or use hybrid cgroups here).
# Skips without podman or debootstrap.
#   usage: container_test.sh REPO_ROOT SIM_EXE
set -euo pipefail
root=$(realpath "$1") sim_exe=$(realpath "$2")
command -v podman >/dev/null || { echo "SKIP: no podman (apt-get install -y podman runc)"; exit 0; }
command -v debootstrap >/dev/null || { echo "SKIP: no debootstrap"; exit 0; }
limits=(--ulimit "nofile=$(ulimit -Hn):$(ulimit -Hn)" --ulimit "nproc=1000:1000")
pod() { podman --runtime runc --cgroup-manager cgroupfs "$@"; }
# Per run: the container and the image tag (two test runs at once must not share them).
base=localhost/mppi-base:bookworm image=localhost/mppi-server:cpu-test-$$
name=mppi-container-test-$$
work=$(mktemp -d)
trap 'pod rm -f "$name" >/dev/null 2>&1 || true; pod rmi "$image" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT

# The base image once per machine, under a lock (a parallel run waits for it).
exec 9>/tmp/mppi-container-base.lock
flock 9
if ! pod image exists "$base"; then
  echo "== debootstrap bookworm (minbase) -> $base"
  debootstrap --variant=minbase bookworm "$work/rootfs" http://deb.debian.org/debian > "$work/debootstrap.log" 2>&1 ||
    { echo "FAIL: debootstrap"; tail -20 "$work/debootstrap.log"; exit 1; }
  tar -C "$work/rootfs" -c . | pod import - "$base" >/dev/null
  rm -rf "$work/rootfs"
fi
flock -u 9

echo "== podman build --target cpu (compiles the server in the image: minutes)"
start=$(date +%s)
pod build --network host "${limits[@]}" --build-arg BASE="$base" -f "$root/deploy/container/Containerfile" \
  --target cpu -t "$image" "$root" > "$work/build.log" 2>&1 || { echo "FAIL: podman build"; tail -40 "$work/build.log"; exit 1; }
echo "built in $(( $(date +%s) - start )) s: $(pod image inspect "$image" --format '{{.Size}}' | awk '{printf "%.0f MB", $1 / 1e6}')"

port=$((20000 + RANDOM % 20000)) mport=$((port + 1))
# The image's entrypoint with its listen addresses moved to free ports (host networking).
# arguments replace the image's default flags (CMD), as a Kubernetes container's `args` do
pod run -d --name "$name" --network host "${limits[@]}" "$image" \
  --listen 127.0.0.1:$port --metrics 127.0.0.1:$mport --threads 1 \
  --primitive-db /var/lib/mppi/primitives.db > /dev/null
for _ in $(seq 150); do
  pod logs "$name" 2>&1 | grep -q listening && break
  [[ $(pod inspect "$name" --format '{{.State.Running}}') == true ]] || break
  sleep 0.2
done
pod logs "$name" 2>&1 | grep -q listening || { echo "FAIL: the containerised server did not start"; pod logs "$name"; exit 1; }
pod logs "$name" 2>&1 | grep -E "primitive|listening" | head -3

"$sim_exe" --server 127.0.0.1:$port --track "$root/data/tracks/eval-1.json" --reference primitive \
  --require-success > "$work/sim.txt" 2>&1 ||
  { echo "FAIL: the flight against the container"; cat "$work/sim.txt"; pod logs "$name" | tail; exit 1; }
grep -E "^\| eval-1" "$work/sim.txt"
# Read whole, then searched: `curl | grep -q` under pipefail fails when grep stops reading early.
metrics=$(curl -sf http://127.0.0.1:$mport/metrics) || { echo "FAIL: the container's /metrics did not answer"; exit 1; }
grep -q "^mppi_primitive_query_duration_seconds_count [1-9]" <<< "$metrics" ||
  { echo "FAIL: the container's /metrics shows no primitive query"; exit 1; }
echo "PASS"
