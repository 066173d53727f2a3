#!/usr/bin/env bash
# `mppi-db seed`: every waypoint triplet of a track solved and stored; Alg. 6 then answers each
# triplet of that track from its bin with the seeded primitive (w3 within 0.3 m: the tolerance,
# the cut at w1 and the 0.01 s samples at speed; a random primitive misses by 1.4 m median); a
# rerun skips them, and an edited course gets only its changed triplets solved; a track with fewer than 3 waypoints or an unknown model is
# refused with a clear line and stores nothing.
# With SHIPPED_DB (data/primitives.db) the same course is seeded into a copy of the shipped file,
# whose centre cells are full: the seeded primitive must still win where its state at w2 lies
# across a cell boundary (the course is flat in places: dz = 0 is one).
#   usage: seed_command.sh MPPI_DB [SHIPPED_DB]
set -euo pipefail
tool=$(realpath "$1")
shipped=${2:+$(realpath "$2")}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
fail() { echo "FAIL: $*"; cat ./*.log 2>/dev/null | tail -20; exit 1; }
echo '{"name": "course", "start": [0, 0, 5], "waypoints": [[4, 0, 5], [7, 3, 5], [5, 7, 6], [1, 7, 6], [0, 3, 5]]}' > course.json
echo '{"name": "short", "start": [0, 0, 5], "waypoints": [[4, 0, 5], [7, 3, 5]]}' > short.json
"$tool" --db p.db init >/dev/null
"$tool" --db p.db seed --track course.json --nodes 10 >seed.log 2>&1 || fail "seed failed"
cat seed.log
grep -q "seed course: 3 stored, 0 already there, 0 failed" seed.log || fail "not 3 triplets stored"
[[ $(grep -c "triplet [123]/3: primitive" seed.log) -eq 3 ]] || fail "no progress line per triplet"
# The whole course's flight too (the model's default tolerance), stored once.
grep -q "; whole course: flight [0-9]" seed.log || fail "the whole course's flight was not stored"
[[ $(sqlite3 p.db "SELECT count(*) FROM course_flight") -eq 1 ]] || fail "not one course flight"
# Each triplet's query finds its own primitive in the bin of w2.
wp=("4 0 5" "7 3 5" "5 7 6" "1 7 6" "0 3 5")
for k in 0 1 2; do
  # shellcheck disable=SC2086
  "$tool" --db p.db query --w1 ${wp[k]} --w2 ${wp[k + 1]} --w3 ${wp[k + 2]} > "query-$k.log" 2>&1 || fail "query $k"
  cat "query-$k.log"
  grep -qE "source (bin|neighbour_bin), primitive $((k + 1))," "query-$k.log" ||
    fail "triplet $k not answered by its own primitive"
  miss=$(sed -n 's/.*w3 within \([0-9.]*\) m.*/\1/p' "query-$k.log")
  awk -v m="$miss" 'BEGIN { exit !(m <= 0.3) }' || fail "triplet $k misses w3 by $miss m"
done
"$tool" --db p.db seed --track course.json --nodes 10 >again.log 2>&1 || fail "rerun failed"
grep -q "seed course: 0 stored, 3 already there, 0 failed" again.log || fail "the rerun did not skip the seeded triplets"
grep -q "; whole course: already there" again.log || fail "the rerun solved the whole course again"
[[ $(sqlite3 p.db "SELECT count(*) FROM primitive") -eq 3 ]] || fail "a rerun stored duplicates"
[[ $(sqlite3 p.db "SELECT count(*) FROM primitive WHERE solver LIKE '%seeded: track course triplet%'") -eq 3 ]] ||
  fail "the provenance does not name the track"
# The course edited under the same name: only the triplet through the moved waypoint is solved.
sed 's/\[0, 3, 5\]\]/[0, 2, 5]]/' course.json > edited.json
"$tool" --db p.db seed --track edited.json --nodes 10 >edited.log 2>&1 || fail "seeding the edited course failed"
grep -q "seed course: 1 stored, 2 already there, 0 failed" edited.log || fail "the edit was not solved alone: $(tail -1 edited.log)"
sqlite3 p.db "PRAGMA foreign_keys = ON; DELETE FROM primitive WHERE id = (SELECT max(id) FROM primitive)"
if "$tool" --db p.db seed --track short.json >short.log 2>&1; then fail "a 2-waypoint track was accepted"; fi
grep -q "has 2 waypoints; a primitive passes 3" short.log || fail "no clear line for a short track: $(cat short.log)"
if "$tool" --db p.db seed --track course.json --model nosuch >model.log 2>&1; then fail "an unknown model was accepted"; fi
grep -q "unknown drone model 'nosuch'" model.log || fail "no clear line for an unknown model: $(cat model.log)"
[[ $(sqlite3 p.db "SELECT count(*) FROM primitive") -eq 3 ]] || fail "a refused seed stored something"
"$tool" --db p.db check | tail -1
if [[ -n $shipped ]]; then
  cp "$shipped" s.db
  first=$(($(sqlite3 s.db "SELECT max(id) FROM primitive") + 1))
  "$tool" --db s.db seed --track course.json --nodes 10 >shipped.log 2>&1 || fail "seed into the shipped copy failed"
  for k in 0 1 2; do
    # shellcheck disable=SC2086
    "$tool" --db s.db query --w1 ${wp[k]} --w2 ${wp[k + 1]} --w3 ${wp[k + 2]} > "shipped-$k.log" 2>&1 || fail "query $k"
    cat "shipped-$k.log"
    grep -qE "primitive $((first + k))," "shipped-$k.log" || fail "shipped copy: triplet $k not answered by its seeded primitive"
  done
fi
echo "PASS"
