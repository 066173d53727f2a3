#!/usr/bin/env bash
# Interleaved A/B of kernel variants in one device call, then the bundle's GPU tests (parity of
# the newest build), a Nsight Compute profile of the first variant (stall reasons per SASS
# instruction; NCU_VARIANTS=2 profiles the second as well) and the first variant's SASS. Each
# VARIANTS line is "label executable [flags...]", run from .gpu/bin at K=512 N=20 with the
# primitive terms and lambda 10; a block-size sweep is lines like "t64 cuda_iteration_bench
# --block-threads 64". Seven files come back (the device tool returns 8 at most): device.txt,
# bench.txt, gpu_tests.txt, details.txt, source-sass.csv.gz, the profile and sass.txt.gz.
#   usage: VARIANTS=$'new cuda_iteration_bench\nmain cuda_iteration_bench_main' [ROUNDS=3] [TESTS=1]
#          [NCU=1] [NCU_VARIANTS=1] bench/gpu_variants_ab.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
source "$(dirname "$0")/gpu_stages.sh"
gpu_call_setup "$out"
args=(--iterations 3000 --rollouts 512 --horizons 20 --primitive-terms --lambda 10)
mapfile -t variants <<< "${VARIANTS:?VARIANTS: one \"label executable [flags]\" a line}"

echo "== K=512 N=20 primitive terms lambda 10, median / p99 [us], rounds interleaved"
for round in $(seq "${ROUNDS:-3}"); do
  for line in "${variants[@]}"; do
    read -r label exe flags <<< "$line"
    # shellcheck disable=SC2086 # the flags are words
    timeout 60 "$bin/$exe" "${args[@]}" $flags > "$out/one.txt" 2>&1
    { echo "=== $label ($exe $flags) round $round"; cat "$out/one.txt"; } >> "$out/bench.txt"
    printf '%-22s round %s  ' "$label" "$round"
    grep -E "^\| 512" "$out/one.txt" | tr -s ' ' | tr '\n' ' '
    grep -E "rollouts and partial sums|combined and written|batch published" "$out/one.txt" | grep -oE "[0-9.]+ *\|?$" | tr -d '| ' | tr '\n' ' '
    echo
  done
done
rm -f "$out/one.txt"
[[ ${TESTS:-1} == 0 ]] || gpu_tests_stage "$out"

ncu=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu 2>/dev/null | head -1)
if [[ ${NCU:-1} == 1 && -n $ncu ]]; then
  echo "== ncu: 3 launches of the batch kernel of the first ${NCU_VARIANTS:-1} variant(s), full set"
  for line in "${variants[@]:0:${NCU_VARIANTS:-1}}"; do
    read -r label exe flags <<< "$line"
    # shellcheck disable=SC2086
    timeout 240 "$ncu" --clock-control none -k regex:mppiBatchKernel --launch-skip 50 --launch-count 3 --set full \
      --import-source yes -f -o "$out/profile-$label" "$bin/$exe" --iterations 100 --rollouts 512 --horizons 20 \
      --primitive-terms --lambda 10 $flags > /dev/null 2>> "$out/details.txt"
    { echo "=== $label"; "$ncu" --import "$out/profile-$label.ncu-rep" --page details; } >> "$out/details.txt" 2>&1
    grep -E "^  [a-zA-Z]|Duration|Registers Per|Issue Slots Busy|No Eligible|Warp Cycles Per Issued|Executed Ipc A" \
      <("$ncu" --import "$out/profile-$label.ncu-rep" --page details 2>&1) | grep -vE "^  (Section|----)" | head -14 \
      | sed "s/^/$label /"
  done
  "$ncu" --import "$out/profile-${variants[0]%% *}.ncu-rep" --page source --print-source sass --csv 2>&1 \
    | gzip > "$out/source-sass.csv.gz"
  [[ ${NCU_VARIANTS:-1} -lt 2 ]] || rm -f "$out/profile-${variants[1]%% *}.ncu-rep"  # the file count: one profile back
fi
if command -v cuobjdump >/dev/null; then
  read -r _ exe _ <<< "${variants[0]}"
  cuobjdump -sass "$bin/$exe" 2>/dev/null | gzip > "$out/sass.txt.gz"
fi
