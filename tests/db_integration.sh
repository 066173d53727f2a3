#!/usr/bin/env bash
# The primitive database through its tools: mppi-db init/import/stats/query/check/export/reindex/solve,
# the README's SQL curation in the sqlite3 shell (deletes cascade to bins), bad files refused,
# and a curator deleting while mppi-server --primitive-db holds the file open.
#   usage: db_integration.sh MPPI_DB MAKE_SYNTHETIC MPPI_SERVER
set -euo pipefail
mppi_db=$1 make_synthetic=$2 server_exe=$3
work=$(mktemp -d)
trap 'kill $pid 2>/dev/null || true; rm -rf "$work"' EXIT
pid=
db="$work/p.db"
"$make_synthetic" --count 200 "$work/in.json"
"$mppi_db" --db "$db" init
"$mppi_db" --db "$db" import "$work/in.json" 2>"$work/progress.txt"
grep -q "import \[" "$work/progress.txt"                   # a progress bar was drawn
"$mppi_db" --db "$db" stats | grep -q "| thesis-sim | 200 |"
"$mppi_db" --db "$db" query --w1 0 0 5 --w2 4 0 5 --w3 4 3 6 | grep -q "^source "
# a triplet the server's QueryPrimitive refuses is refused here too (w1 = w2 was answered)
if "$mppi_db" --db "$db" query --w1 0 0 5 --w2 0 0 5 --w3 4 3 6 2>"$work/query.err"; then echo "w1 = w2 answered"; exit 1; fi
grep -q "at least 0.2 m apart" "$work/query.err"
"$mppi_db" --db "$db" check | grep -q ": ok"
"$mppi_db" --db "$db" export "$work/out.json"
# a folder given as the file is refused, and nothing is left beside it (it said "exported")
mkdir "$work/folder"
if "$mppi_db" --db "$db" export "$work/folder" 2>"$work/export.err"; then echo "export into a folder succeeded"; exit 1; fi
grep -q "is a folder" "$work/export.err"
test ! -e "$work/folder.tmp"
"$mppi_db" --db "$db" reindex --model thesis-sim | grep -q "reindexed 200 primitives"
# the time-optimal flight through a user's own track (no database needed), and its CSV
echo '{"start": [0, 0, 5], "waypoints": [[3, 0, 5], [3, 3, 6], [0, 3, 5]]}' >"$work/track.json"
"$mppi_db" solve --track "$work/track.json" --csv "$work/solved.csv" | tee "$work/solve.txt"
grep -qE "time-optimal [0-9.]+ s \(converged\), checks passed" "$work/solve.txt"
[[ $(wc -l <"$work/solved.csv") -gt 40 ]]
if "$mppi_db" solve --track "$work/track.json" --model no-such-drone 2>"$work/err.txt"; then echo "unknown model accepted"; exit 1; fi
grep -q "unknown drone preset" "$work/err.txt"

# README curation: delete the ten slowest; their bins go with them.
before=$(sqlite3 "$db" "SELECT count(*) FROM primitive_bin")
sqlite3 "$db" "PRAGMA foreign_keys = ON; DELETE FROM primitive WHERE id IN (SELECT id FROM primitive_summary ORDER BY mean_speed_m_s LIMIT 10);"
test "$(sqlite3 "$db" "SELECT count(*) FROM primitive")" = 190
after=$(sqlite3 "$db" "SELECT count(*) FROM primitive_bin")
test "$after" -lt "$before"
test "$(sqlite3 "$db" "SELECT count(*) FROM primitive_bin WHERE primitive_id NOT IN (SELECT id FROM primitive)")" = 0
sqlite3 "$db" "WITH RECURSIVE xy(b) AS (SELECT 0 UNION ALL SELECT b + 1 FROM xy WHERE b < 23), z(b) AS (SELECT 30 UNION ALL SELECT b + 1 FROM z WHERE b < 49) SELECT count(*) FROM xy, z WHERE NOT EXISTS (SELECT 1 FROM primitive_bin p JOIN drone_model m ON m.id = p.model_id WHERE m.name = 'thesis-sim' AND p.bin_xy = xy.b AND p.bin_z = z.b);" >/dev/null
"$mppi_db" --db "$db" check | grep -q ": ok"

# Bad files get a clear message and a non-zero exit, and nothing is created.
echo "not a database" > "$work/bad.db"
if "$mppi_db" --db "$work/bad.db" stats 2>"$work/err.txt"; then exit 1; fi
grep -q "cannot open as a primitive database" "$work/err.txt"
if "$mppi_db" --db "$work/missing.db" stats 2>/dev/null; then exit 1; fi
test ! -e "$work/missing.db"
echo '{"format": "mppi-primitives", "version": 1, "primitives": [{"model": "thesis-sim"}]}' > "$work/broken.json"
if "$mppi_db" --db "$db" import "$work/broken.json" 2>"$work/err.txt"; then exit 1; fi
grep -q "primitives\[0\]" "$work/err.txt"

# Curators can write while a server holds the file open (that the server then sees the change
# is checked in primitive_service_tests).
port=$((20000 + RANDOM % 20000))
"$server_exe" --listen 127.0.0.1:$port --metrics "" --primitive-db "$db" >"$work/server.log" 2>&1 &
pid=$!
for _ in $(seq 50); do grep -q listening "$work/server.log" && break; sleep 0.1; done
grep -q "primitives from" "$work/server.log"
sqlite3 "$db" "PRAGMA foreign_keys = ON; DELETE FROM primitive WHERE id IN (SELECT id FROM primitive LIMIT 40);"
test "$(sqlite3 "$db" "SELECT count(*) FROM primitive")" = 150
kill -TERM $pid; wait $pid
echo "db integration: ok"
