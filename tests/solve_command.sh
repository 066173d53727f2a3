#!/usr/bin/env bash
# `mppi-db solve` on a user's own track (issue 16): the time-optimal flight printed with its
# per-segment times, --csv per node, --json in the import format (importable again), --import
# into the --db file; a track without exactly 3 waypoints is refused for --json/--import with
# a clear line, and still solves for --csv.
#   usage: solve_command.sh MPPI_DB
set -euo pipefail
tool=$(realpath "$1")
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
fail() { echo "FAIL: $*"; cat ./*.log 2>/dev/null | tail -20; exit 1; }
echo '{"start": [0, 0, 5], "waypoints": [[4, 0, 5], [7, 3, 5], [5, 7, 6]]}' > three.json
echo '{"start": [0, 0, 5], "waypoints": [[4, 0, 5], [7, 3, 5], [5, 7, 6], [1, 7, 6], [0, 3, 5]]}' > five.json
"$tool" --db p.db init >/dev/null
"$tool" --db p.db solve --track three.json --nodes 10 --end rest --csv flight.csv --json primitive.json --import >solve.log 2>&1 \
  || fail "solve failed"
cat solve.log
grep -q "time-optimal .* s (converged), checks passed" solve.log || fail "no converged, checked flight"
[[ $(grep -c "segment" solve.log) -eq 3 ]] || fail "not one line per segment"
[[ $(sqlite3 p.db "SELECT count(*) FROM primitive") -eq 1 ]] || fail "--import stored nothing"
rows=$(($(wc -l < flight.csv) - 1))
((rows >= 31)) || fail "--csv has $rows nodes (3 segments x 10 + 1 expected)"
"$tool" --db q.db init >/dev/null
"$tool" --db q.db import primitive.json >import.log 2>&1 || fail "--json output does not import"
# The same primitive: inputs to the bit, the same samples (the text route normalises each
# quaternion once more, which may move its last bit, so the states are not compared bitwise).
same=$(sqlite3 p.db "ATTACH 'q.db' AS q; SELECT count(*) FROM main.primitive a, q.primitive b WHERE
  a.rotor_thrusts = b.rotor_thrusts AND a.controls = b.controls AND a.state_count = b.state_count AND
  a.duration_s = b.duration_s AND a.w3_x = b.w3_x")
[[ $same -eq 1 ]] || fail "the imported JSON differs from --import's primitive"
if "$tool" --db p.db solve --track five.json --nodes 10 --import >five.log 2>&1; then fail "5 waypoints imported"; fi
grep -q "exactly 3 waypoints" five.log || fail "the refusal does not say why"
"$tool" solve --track five.json --nodes 10 --csv five.csv >five-csv.log 2>&1 || fail "a 5-waypoint flight did not solve"
[[ $(grep -c "segment" five-csv.log) -eq 5 ]] || fail "5 segments expected"
echo "PASS"
