#!/usr/bin/env bash
# Issue 13's experiments on the realistic plant, against a running mppi-server (--primitive-db):
#   table58     thesis Table 5.8: the x500 (its preset, estimation noise 1x) on eval-1 with the
#               linear reference at rising speed (the thesis's n_steps 200..50 steps per leg at
#               100 Hz), and n_steps 80 without the leash, then within 6 and 8 m/s^2
#   table58-close  the same sweep on eval-2 with the x500-close-tracking settings (no leash), and
#               n_steps 80 on every evaluation track with them
#   latency     the x500 on the evaluation tracks with 0/10/20/50 ms command latency, delay
#               compensation off and on
#   robustness  the x500 against mass error, drag, wind with gusts, estimation noise
#   guided      the x500 guided by its own primitives and by its missions' course flights, and the
#               thesis drone on the realistic plant
# Each configuration is one mppi-experiment run (OUT/NAME/), summarised into OUT/PART.md tables;
# scripts/plot_realistic.py OUT draws them.
#   usage: scripts/realistic_experiments.sh [--server HOST:PORT] [--runs R] [--out DIR] [PART ...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
exp=${MPPI_EXPERIMENT:-$root/build/sim_client/mppi-experiment}
server=127.0.0.1:50051 runs=5 out=realistic-out parts=()
while (($#)); do
  case $1 in
    --server) server=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n 2,13p "$0"; exit 0 ;;
    *) parts+=("$1"); shift ;;
  esac
done
((${#parts[@]})) || parts=(table58 latency robustness guided)
mkdir -p "$out"
eval_tracks=("$root"/data/tracks/eval-{1,2,3,4}.json)
x500=(--preset mrs-x500 --plant realistic --estimation-noise 1 --waypoint-radius-m 1.0)

# fly NAME RUNS [mppi-experiment flags]: one configuration, progress on stderr, a line per config.
fly() {
  local name=$1 n=$2
  shift 2
  echo "realistic_experiments: $name" >&2
  "$exp" --server "$server" --runs "$n" --parallel "$(nproc)" --out "$out/$name" "$@" > "$out/$name.txt" 2> "$out/$name.err" ||
    { echo "realistic_experiments: $name failed (see $out/$name.err)" >&2; return 1; }
}

# summarise TABLE_NAME CONFIG...: one markdown row per configuration, over all its runs.
summarise() {
  local table=$1
  shift
  python3 - "$out" "$table" "$@" <<'PY'
import csv, statistics, sys, os
out, table, configs = sys.argv[1], sys.argv[2], sys.argv[3:]
def mean_std(v):
    return (statistics.mean(v), statistics.pstdev(v)) if v else (float('nan'), 0.0)
rows = []
for c in configs:
    name, _, label = c.partition('=')
    runs = list(csv.DictReader(open(os.path.join(out, name, 'runs.csv'))))
    opt = {r['track']: r['time_optimal_s'] for r in csv.DictReader(open(os.path.join(out, name, 'time_optimal.csv')))}
    ok = [r for r in runs if r['success'] == '1']
    wp = [int(r['waypoints_passed']) for r in runs]
    tot = int(runs[0]['waypoints_total'])
    laps = [float(r['time_s']) for r in runs]
    ratios = [float(r['time_s']) / float(opt[r['track']]) for r in runs if opt.get(r['track'])]
    dref = [float(r['reference_distance_mean_m']) for r in runs]
    dmax = max(float(r['reference_distance_max_m']) for r in runs)
    sp = [float(r['speed_mean_m_s']) for r in runs]
    smax = max(float(r['speed_max_m_s']) for r in runs)
    crashes = sum(1 for r in runs if r['crash'])
    rows.append(f"| {label or name} | {len(runs)} | {100.0 * len(ok) / len(runs):.0f} | {min(wp)}-{max(wp)}/{tot} | "
                f"{crashes} | {mean_std(laps)[0]:.2f} +- {mean_std(laps)[1]:.2f} | "
                + (f"{statistics.mean(ratios):.2f}x" if ratios else "-") +
                f" | {mean_std(dref)[0]:.2f} +- {mean_std(dref)[1]:.2f} | {dmax:.2f} | "
                f"{mean_std(sp)[0]:.2f} | {smax:.2f} |")
hdr = ("| configuration | runs | successful [%] | waypoints passed | crashes | time [s] | lap / time-optimal | "
       "d_ref avg [m] | d_ref max [m] | speed avg [m/s] | speed max [m/s] |\n" + "| --- " * 11 + "|")
open(os.path.join(out, table + '.md'), 'w').write(hdr + "\n" + "\n".join(rows) + "\n")
print(hdr); print("\n".join(rows))
PY
}

for part in "${parts[@]}"; do
  case $part in
    table58)
      # The thesis's timing: every leg between waypoints takes n_steps steps at 100 Hz
      # (reference_pair_time_s), so short legs are slow and long ones fast (at n_steps 80 on eval-1:
      # 3.9 to 7.0 m/s, mean 5.3 m/s), with the preset's 3 m leash. Then n_steps 80 without the
      # leash (the thesis's reference is purely time-indexed; ours still waits at a waypoint not yet
      # passed), and with the reference accelerating and braking within A m/s^2
      # (reference_max_accel_m_s2) instead of jumping to full speed from rest and at each corner.
      configs=()
      for n in 200 170 140 110 80 50; do
        pair=$(python3 -c "print(round($n * 0.01, 2))")
        fly "t58-n$n" $((runs * 2)) "${x500[@]}" --track "${eval_tracks[0]}" --variants linear --reference-pair-time-s "$pair"
        configs+=("t58-n$n=n_steps $n (every leg $pair s)")
      done
      fly "t58-n80-free" $((runs * 2)) "${x500[@]}" --track "${eval_tracks[0]}" --variants linear \
        --reference-pair-time-s 0.8 --reference-max-lead-m 100
      configs+=("t58-n80-free=n_steps 80, no leash")
      for accel in 6 8; do
        fly "t58-n80-a$accel" $((runs * 2)) "${x500[@]}" --track "${eval_tracks[0]}" --variants linear \
          --reference-pair-time-s 0.8 --reference-max-lead-m 100 --reference-max-accel-m-s2 "$accel"
        configs+=("t58-n80-a$accel=n_steps 80, no leash, within $accel m/s^2")
      done
      summarise table58 "${configs[@]}" ;;
    table58-close)
      # The thesis's reference (timed legs, no leash) held by the x500-close-tracking settings
      # (core/preset_settings.cpp). eval-2 carries the sweep: at n_steps 80 the best flight
      # scripts/reference_tracking_bound.py finds from rest keeps 0.79 m there, against 1.30 m on
      # eval-1 and 1.06 m on eval-4, whose first legs start the reference too fast for any flight
      # the search finds to stay within 1 m (docs/realistic-plant.md, 2026-12-24).
      close=("${x500[@]}" --settings-preset x500-close-tracking --variants linear)
      configs=()
      for n in 200 170 140 110 80 50; do
        pair=$(python3 -c "print(round($n * 0.01, 2))")
        fly "t58c-n$n" $((runs * 2)) "${close[@]}" --track "${eval_tracks[1]}" --reference-pair-time-s "$pair"
        configs+=("t58c-n$n=eval-2, n_steps $n (every leg $pair s)")
      done
      for i in 0 2 3; do
        fly "t58c-n80-eval-$((i + 1))" $((runs * 2)) "${close[@]}" --track "${eval_tracks[i]}" --reference-pair-time-s 0.8
        configs+=("t58c-n80-eval-$((i + 1))=eval-$((i + 1)), n_steps 80")
      done
      summarise table58-close "${configs[@]}" ;;
    latency)
      configs=()
      for ms in 0 10 20 50; do
        for dc in off predict; do
          fly "lat-$ms-$dc" "$runs" "${x500[@]}" --track "${eval_tracks[@]}" --variants linear --latency-ms "$ms" \
            --delay-compensation "$dc"
          configs+=("lat-$ms-$dc=$ms ms, compensation $dc")
        done
      done
      summarise latency "${configs[@]}" ;;
    robustness)
      configs=()
      for scale in 0.8 1.2; do  # the plant's mass off by -20 / +20 % (the controller keeps 2.0 kg)
        python3 -c "import json,sys; a=json.load(open('$root/data/airframes/mrs-x500.json')); a['mass_kg']*=$scale; \
a['inertia_kg_m2']=[j*$scale for j in a['inertia_kg_m2']]; json.dump(a, open('$out/x500-mass-$scale.json','w'))"
        fly "mass-$scale" "$runs" --preset mrs-x500 --plant realistic --estimation-noise 1 --waypoint-radius-m 1.0 \
          --plant-airframe "$out/x500-mass-$scale.json" --track "${eval_tracks[@]}" --variants linear
        configs+=("mass-$scale=plant mass x $scale")
      done
      for drag in 0 2; do
        python3 -c "import json; a=json.load(open('$root/data/airframes/mrs-x500.json')); a['drag_coefficient_n_s2_m2']*=$drag; \
json.dump(a, open('$out/x500-drag-$drag.json','w'))"
        fly "drag-$drag" "$runs" --preset mrs-x500 --plant realistic --estimation-noise 1 --waypoint-radius-m 1.0 \
          --plant-airframe "$out/x500-drag-$drag.json" --track "${eval_tracks[@]}" --variants linear
        configs+=("drag-$drag=drag x $drag")
      done
      for wind in 2 5; do
        fly "wind-$wind" "$runs" "${x500[@]}" --track "${eval_tracks[@]}" --variants linear --wind "$wind" 0 0 --gusts 1 2
        configs+=("wind-$wind=wind $wind m/s + gusts 1 m/s")
      done
      fly "noise-3" "$runs" "${x500[@]}" --track "${eval_tracks[@]}" --variants linear --estimation-noise 3
      configs+=("noise-3=estimation noise 3x")
      fly "baseline" "$runs" "${x500[@]}" --track "${eval_tracks[@]}" --variants linear
      configs+=("baseline=as shipped (noise 1x)")
      summarise robustness "${configs[@]}" ;;
    guided)
      # Its database primitives only (a course flight the server holds for these tracks stays unused),
      # then each mission prepared and its own whole-course flight flown (the preset's time scale).
      fly "x500-guided" "$runs" "${x500[@]}" --track "${eval_tracks[@]}" --variants primitive --course-flight-time-scale 0
      fly "x500-course" "$runs" "${x500[@]}" --track "${eval_tracks[@]}" --variants primitive --prepare-mission
      fly "x500-linear" "$runs" "${x500[@]}" --track "${eval_tracks[@]}" --variants linear
      fly "thesis-realistic-linear" "$runs" --plant realistic --estimation-noise 1 --track "${eval_tracks[@]}" --variants linear
      fly "thesis-realistic-primitive" "$runs" --plant realistic --estimation-noise 1 --track "${eval_tracks[@]}" --variants primitive
      summarise guided "x500-linear=x500, linear" "x500-guided=x500, its primitives" \
        "x500-course=x500, its prepared missions' course flights" \
        "thesis-realistic-linear=thesis-sim on the realistic plant, linear" \
        "thesis-realistic-primitive=thesis-sim on the realistic plant, primitives" ;;
    *) echo "realistic_experiments: unknown part $part (table58 latency robustness guided)" >&2; exit 2 ;;
  esac
done
