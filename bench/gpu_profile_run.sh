#!/usr/bin/env bash
# Where the batch kernel's time goes, in one device call: the K=512 N=20 iteration (primitive
# terms, lambda 10) at each block size, then Nsight Compute over a few of its launches (stall
# reasons per SASS instruction) and the kernel's SASS, for reading here without device time.
# Six files come back (the device tool returns 8 at most). Expects .gpu/ (scripts/gpu_bundle.sh, built with -lineinfo for the source view).
#   usage: [TESTS=0] [ROUNDS=2] [BLOCKS="32 64 128"] bench/gpu_profile_run.sh OUT
# TESTS=1 runs the bundle's gpu_tests first (gpu_tests.txt: a seventh file).
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
source "$(dirname "$0")/gpu_stages.sh"
gpu_call_setup "$out"
[[ ${TESTS:-0} == 0 ]] || gpu_tests_stage "$out"
args=(--iterations 3000 --rollouts 512 --horizons 20 --primitive-terms --lambda 10)

echo "== K=512 N=20 primitive terms lambda 10, median / p99 [us], by block threads, rounds interleaved"
for round in $(seq "${ROUNDS:-2}"); do
  for threads in ${BLOCKS:-32 64 128}; do
    for exe in "$bin"/cuda_iteration_bench*; do
      name=$(basename "$exe")
      timeout 60 "$exe" "${args[@]}" --block-threads "$threads" > "$out/one.txt" 2>&1
      { echo "=== $name threads $threads round $round"; cat "$out/one.txt"; } >> "$out/bench.txt"
      grep -E "^\| 512" "$out/one.txt" | sed "s/^/$name threads $threads round $round /"
      grep -E "rollouts and partial sums" "$out/one.txt" | sed "s/^/    /"
    done
  done
done
rm -f "$out/one.txt"

ncu=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu 2>/dev/null | head -1)
if [[ -z $ncu ]]; then
  echo "no ncu on this machine"
else
  echo "== ncu ($ncu), 3 launches of the batch kernel, full set"
  timeout 300 "$ncu" --clock-control none -k regex:mppiBatchKernel --launch-skip 50 --launch-count 3 --set full \
    --import-source yes -f -o "$out/profile" "$bin/cuda_iteration_bench" --iterations 100 --rollouts 512 \
    --horizons 20 --primitive-terms --lambda 10 > "$out/details.txt" 2>&1
  tail -3 "$out/details.txt"
  "$ncu" --import "$out/profile.ncu-rep" --page details >> "$out/details.txt" 2>&1
  "$ncu" --import "$out/profile.ncu-rep" --page source --print-source sass --csv > "$out/source-sass.csv" 2>&1
  gzip -f "$out/source-sass.csv"
  grep -E "Duration|Registers Per|Achieved Occupancy|Executed Ipc A|Issue Slots Busy|Stall|No Eligible|Warp Cycles Per Issued" \
    "$out/details.txt" | head -24
fi
if command -v cuobjdump >/dev/null; then
  cuobjdump -sass "$bin/cuda_iteration_bench" 2>/dev/null | gzip > "$out/sass.txt.gz"
  ls -la "$out/sass.txt.gz"
fi
