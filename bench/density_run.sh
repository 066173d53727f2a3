#!/usr/bin/env bash
# Issue 11's density study in one command: extend a copy of the shipped primitive file to COUNT
# thesis-sim primitives (seeds 1001..COUNT, resumable), then measure Alg. 6's miss at w3 and the
# query latency per size (bench/db_density_bench) and fly the primitive variant on the four
# evaluation tracks with the shipped file and with the large one (lockstep: lap times do not
# depend on the machine). CPU only; meant for a many-core box (e.g. the device machine's 16).
#   usage: [COUNT=16000] [JOBS=$(nproc)] [RUNS=20] [GEN_LIMIT_S=0] bench/density_run.sh OUT
# BIN: where the executables are (default .gpu/bin when bundled, else build/...).
# GEN_LIMIT_S > 0 stops the generation after that many seconds (a rerun resumes it) and skips the
# rest, so a call with a time limit returns what it has. The large file stays in .density/.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/server_process.sh"
out=${1:?usage: bench/density_run.sh OUT}
count=${COUNT:-16000} jobs=${JOBS:-$(nproc)} runs=${RUNS:-20} limit=${GEN_LIMIT_S:-0}
mkdir -p "$out" "$root/.density"
# Each tool from BIN, else from the GPU bundle when it carries that tool (a device call), else
# from build/ (a bundle made for another call may hold only some of them).
[[ -d $root/.gpu/lib ]] && export LD_LIBRARY_PATH=$root/.gpu/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
tool() {
  if [[ -n ${BIN:-} ]]; then echo "$BIN/$2"; elif [[ -x $root/.gpu/bin/$2 ]]; then echo "$root/.gpu/bin/$2"
  else echo "$root/build/$1/$2"; fi
}
db_tool=$(tool db mppi-db)
bench=$(tool bench db_density_bench)
server=$(tool server mppi-server)
experiment=$(tool sim_client mppi-experiment)
big=$root/.density/primitives-$count.db
[[ -f $big ]] || cp "$root/data/primitives.db" "$big"

echo "== generate: seeds 1..$count of thesis-sim into $big, $jobs jobs (1..1000 are the shipped ones)"
start=$(date +%s)
gen=("$db_tool" --db "$big" generate --model thesis-sim --count "$count" --jobs "$jobs")
if ((limit > 0)); then timeout -s INT "$limit" "${gen[@]}"; else "${gen[@]}"; fi > "$out/generate.txt" 2>&1
rc=$?
echo "generate rc $rc after $(($(date +%s) - start)) s"
tail -n 5 "$out/generate.txt"
"$db_tool" --db "$big" stats > "$out/stats.txt" 2>&1
grep -i "thesis-sim" "$out/stats.txt" | head -3
((rc == 0)) || { echo "generation not finished: rerun to resume"; exit 0; }

echo "== db_density_bench (one thread): miss at w3 and query latency"
counts=()
for n in 1000 2000 4000 8000; do ((n < count)) && counts+=("$n"); done
counts+=("$count")
"$bench" --db "$big" --counts "${counts[@]}" > "$out/density.txt" 2>&1
cat "$out/density.txt"

echo "== flights: primitive variant, $runs runs per evaluation track, shipped file against $count"
port=50093
half=$((jobs / 2 > 1 ? jobs / 2 : 1))  # server threads and parallel flights
for file in "$root/data/primitives.db" "$big"; do
  name=$(basename "$file" .db)
  server_start "$out/server-$name.txt" "$server" --threads "$half" --primitive-db "$file" \
    --listen "127.0.0.1:$port" --metrics "" || exit 1
  "$experiment" --server "127.0.0.1:$port" --runs "$runs" --parallel "$half" \
    --variants primitive --no-plots --no-time-optimal --out "$out/flights-$name" \
    --track "$root"/data/tracks/eval-{1,2,3,4}.json > "$out/flights-$name.txt" 2>&1
  echo "-- $name (rc $?)"
  grep -E "^\| eval" "$out/flights-$name.txt"
  server_stop
  port=$((port + 1))
done
