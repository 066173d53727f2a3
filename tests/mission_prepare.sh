#!/usr/bin/env bash
# PrepareMission end to end (mppi-sim --prepare-mission against mppi-server on a copy of the
# shipped database): a course's triplets are solved by the server's helper process and stored
# once, marked with the course's name; the flight then tracks those primitives; a rerun finds
# them stored, and so is the whole course's flight, which a session with
# course_flight_time_scale flies. A server started with --no-mission-solver refuses with a clear line, and one
# whose helper is killed answers UNAVAILABLE while its drones keep flying.
#   usage: mission_prepare.sh SERVER_EXE SIM_EXE SHIPPED_DB
set -euo pipefail
server_exe=$1 sim_exe=$2 shipped=$3
work=$(mktemp -d)
pid=
trap '[[ -z $pid ]] || kill $pid 2>/dev/null || true; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; tail -20 "$work"/*.log; exit 1; }
source "$(dirname "$0")/support/start_server.sh"
cp "$shipped" "$work/p.db"
echo '{"name": "course", "start": [0, 0, 5], "waypoints": [[4, 0, 5], [7, 3, 5], [5, 7, 6], [1, 7, 6], [0, 3, 5]]}' \
  > "$work/course.json"
before=$(sqlite3 "$work/p.db" "SELECT count(*) FROM primitive")

launch() { exec "$server_exe" --listen 127.0.0.1:$port --metrics "" --threads 2 --primitive-db "$work/p.db"; }
start_server "$work/server.log"
fly() {
  "$sim_exe" --server 127.0.0.1:$port --track "$work/course.json" --reference primitive --require-success \
    --csv-dir "$work/csv" "$@"
}
fly --prepare-mission > "$work/first.log" 2>&1 || fail "the prepared flight failed"
grep -q "prepared course for thesis-sim: 3 stored, 0 already there, 0 failed" "$work/first.log" ||
  fail "the course's 3 triplets were not stored"
grep -q "mission prepared .*name=\"\?course\"\? stored=3" "$work/server.log" || fail "the server logged no mission line"
seeded=$(sqlite3 "$work/p.db" "SELECT group_concat(id) FROM primitive WHERE solver LIKE '%seeded: track course triplet%'")
[[ $(tr ',' '\n' <<<"$seeded" | wc -l) -eq 3 ]] || fail "not 3 primitives marked with the course: $seeded"
[[ $(sqlite3 "$work/p.db" "SELECT count(*) FROM primitive") -eq $((before + 3)) ]] || fail "rows other than the 3 added"
# The flight tracked them: the per-step log's primitive_id column holds the seeded ids.
col=$(head -1 "$work/csv/course-run1.csv" | tr ',' '\n' | grep -nx primitive_id | cut -d: -f1)
flown=$(tail -n +2 "$work/csv/course-run1.csv" | cut -d, -f"$col" | sort -u | tr '\n' ' ')
for id in ${seeded//,/ }; do
  grep -qw "$id" <<<"$flown" || fail "seeded primitive $id never tracked (tracked: $flown)"
done
# The whole course's own time-optimal flight is stored beside them, and a session that asks for
# it (course_flight_time_scale) flies it.
[[ $(sqlite3 "$work/p.db" "SELECT count(*) FROM course_flight") -eq 1 ]] || fail "the course flight was not stored"
grep -q "whole course [0-9.]* s time-optimal" "$work/first.log" || fail "the course flight was not reported"
fly --course-flight-time-scale 1.2 > "$work/course.log" 2>&1 || fail "the course flight failed"
grep -q TRACKED_REFERENCE_COURSE_FLIGHT "$work/csv/course-run1.csv" || fail "the session did not fly the course flight"
fly --prepare-mission > "$work/again.log" 2>&1 || fail "the second flight failed"
grep -q "prepared course for thesis-sim: 0 stored, 3 already there, 0 failed" "$work/again.log" ||
  fail "the rerun solved again"
[[ $(sqlite3 "$work/p.db" "SELECT count(*) FROM primitive") -eq $((before + 3)) ]] || fail "the rerun stored duplicates"
[[ $(sqlite3 "$work/p.db" "SELECT count(*) FROM course_flight") -eq 1 ]] || fail "the rerun stored a second course flight"

# The helper killed: PrepareMission says UNAVAILABLE, the server keeps flying drones.
helper=$(pgrep -P "$pid" -x mppi-seeding) || fail "no mppi-seeding helper under the server"
kill -KILL "$helper"
sed -i 's/\[0, 3, 5\]\]/[0, 3, 5], [3, 2, 4]]/' "$work/course.json"  # another course: a solve is needed
if fly --prepare-mission > "$work/gone.log" 2>&1; then fail "prepared with the helper gone"; fi
grep -q "helper is gone.*code 14" "$work/gone.log" || fail "not UNAVAILABLE: $(cat "$work/gone.log")"
fly > "$work/after.log" 2>&1 || fail "the server no longer flies after losing its helper"
kill $pid; wait $pid || fail "the server did not stop cleanly"
pid=

# Without the solver: a clear refusal, nothing stored.
launch() {
  exec "$server_exe" --listen 127.0.0.1:$port --metrics "" --threads 2 --primitive-db "$work/p.db" --no-mission-solver
}
start_server "$work/server2.log"
if fly --prepare-mission > "$work/off.log" 2>&1; then fail "prepared without the solver"; fi
grep -q "prepares no missions: started with --no-mission-solver (code 9)" "$work/off.log" ||
  fail "no clear refusal: $(cat "$work/off.log")"
pgrep -P "$pid" -x mppi-seeding >/dev/null && fail "a helper runs under --no-mission-solver"
echo "mission_prepare: OK"
