# Stages the device-call scripts share (sourced, not run): the GPU tests and the interleaved
# K=512 N=20 iteration pair with and without the primitive reference's terms.
# Expects $bin (the bundle's executables) and LD_LIBRARY_PATH set by the caller.

# usage: gpu_tests_stage OUT
gpu_tests_stage() {
  echo "== gpu_tests"
  timeout 150 "$bin/gpu_tests" 2>&1 | grep -vE "^20[0-9-]+T" > "$1/gpu_tests.txt"
  grep -E "^\[  (PASSED|FAILED)|FAILED|Failure|tolerance|max " "$1/gpu_tests.txt" | head -30
}

# usage: iteration_pair_stage OUT
iteration_pair_stage() {
  echo "== K=512 N=20, linear vs primitive terms, interleaved (median us)"
  local round variant flag
  for round in 1 2; do
    for variant in linear primitive; do
      flag=""; [[ $variant == primitive ]] && flag="--primitive-terms"
      timeout 60 "$bin/cuda_iteration_bench" --iterations 3000 --rollouts 512 --horizons 20 $flag \
        > "$1/iteration-$variant-$round.txt" 2>&1
      grep -E "^\| 512" "$1/iteration-$variant-$round.txt" | sed "s/^/$variant $round /"
    done
  done
}

# One healthy drone (and 64) beside four abusive sessions at the default work cap.
# usage: abusive_stage OUT
abusive_stage() {
  echo "== one healthy drone (and 64) beside 4 abusive sessions K=65536 N=64, 20 s each"
  timeout 120 "$bin/fleet_bench" --backend cuda --drones 1 64 --horizon 40 --seconds 20 --abusive 4 \
    > "$1/abusive.txt" 2>"$1/abusive.err"
  grep -E "^\||beside" "$1/abusive.txt"
}
