#!/usr/bin/env bash
# `mppi-db generate` resumes after being killed: SIGKILL the run (parent and workers) midway,
# rerun it, and every seed ends up tried exactly once, with no primitive stored twice.
#   usage: generator_resume.sh MPPI_DB
set -euo pipefail
tool=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
db=$dir/primitives.db
fail() { echo "FAIL: $*"; tail -n 5 "$dir"/*.log 2>/dev/null; exit 1; }
"$tool" --db "$db" init --model thesis-sim >/dev/null
count=16
setsid "$tool" --db "$db" generate --count $count --jobs 2 --nodes 10 >"$dir/first.log" 2>&1 &
pid=$!
# A busy timeout: a read that meets a writer (or the recovery after the kill) waits instead of
# reading as 0.
logged() { sqlite3 -cmd ".timeout 10000" "$db" "SELECT count(*) FROM generation_log" 2>/dev/null || echo 0; }
for _ in $(seq 600); do [[ $(logged) -ge 3 ]] && break; sleep 0.05; done
kill -9 -- "-$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
# Finished, as the generator counts them (finishedSeeds): logged, or stored by the solver whose
# log row the kill cut off (the import and the log row are two commits).
finished() { sqlite3 -cmd ".timeout 10000" "$db" "SELECT count(*) FROM (SELECT seed FROM generation_log
  UNION SELECT seed FROM primitive WHERE solver LIKE 'ipopt%')"; }
first=$(finished)
echo "killed after $first of $count seeds"
if (( first >= count )); then fail "the run finished before it could be killed"; fi
"$tool" --db "$db" generate --count $count --jobs 2 --nodes 10 >"$dir/second.log" 2>&1
cat "$dir/second.log" | tail -2
grep -q "$first already done" "$dir/second.log" || fail "the rerun did not skip the $first finished seeds"
total=$(finished)  # a seed stored before the kill cut its log row is finished, not redone
dupes=$(sqlite3 "$db" "SELECT count(*) - count(DISTINCT seed) FROM primitive")
stored=$(sqlite3 "$db" "SELECT count(*) FROM generation_log WHERE status = 'stored'")
primitives=$(sqlite3 "$db" "SELECT count(*) FROM primitive")
echo "seeds tried $total, stored $stored, primitives $primitives, duplicates $dupes"
[[ $total -eq $count ]] || fail "$total of $count seeds tried"
[[ $dupes -eq 0 ]] || fail "$dupes primitives stored twice"
(( primitives >= stored )) || fail "logged primitives missing"
"$tool" --db "$db" check | tail -1
echo "PASS"
