#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, no CUDA) in build-fuzz/ and runs each on its
# corpus in fuzz/corpus/ (new inputs it finds are kept in build-fuzz/corpus/, not in the tree).
#   usage: scripts/fuzz.sh [RUNS]      RUNS executions per target (default 20000: the CI's short run;
#                                      issue 12's figure is 1000000)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
runs=${1:-20000}
build=${FUZZ_BUILD_DIR:-$root/build-fuzz}
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMPPI_FUZZ=ON \
  -DMPPI_WITH_CUDA=OFF -DBUILD_TESTING=OFF -DMPPI_CPU_ARCH= >/dev/null
cmake --build "$build" --target control_request_fuzz primitive_request_fuzz primitive_json_fuzz
status=0
for target in control_request primitive_request primitive_json; do
  work="$build/corpus/$target"
  mkdir -p "$work"
  echo "== $target: $runs runs"
  if ! "$build/fuzz/${target}_fuzz" -runs="$runs" -max_len=4096 -timeout=10 -rss_limit_mb=4096 -artifact_prefix="$build/" \
      -print_final_stats=1 "$work" "$root/fuzz/corpus/$target" 2>"$build/$target.log"; then
    status=1
    tail -40 "$build/$target.log"
  fi
  grep -E "stat::number_of_executed_units|Done|ERROR|SUMMARY" "$build/$target.log" | tail -3
done
exit $status
