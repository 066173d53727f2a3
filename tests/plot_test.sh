#!/usr/bin/env bash
# mppi-plot on a recorded flight and on an experiment, both flown here against a real server
# (CPU backend, lockstep): every figure is written, is a PNG of the stated size, and is not
# blank; the experiment command draws its own figures; bad input is one clear line and exit 1.
#   usage: plot_test.sh SERVER_EXE SIM_EXE EXPERIMENT_EXE PLOT_EXE TRACK_JSON
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
server_exe=$(realpath "$1") sim_exe=$(realpath "$2") experiment_exe=$(realpath "$3") plot=$(realpath "$4")
track=$(realpath "$5")
work=$(mktemp -d)
pid=""
trap '[[ -n $pid ]] && kill $pid 2>/dev/null; rm -rf "$work"' EXIT
cd "$work"
/usr/bin/python3 -c "import matplotlib" 2>/dev/null || { echo "SKIP: no python3-matplotlib"; exit 0; }
source "$here/support/start_server.sh"
launch() { exec "$server_exe" --listen 127.0.0.1:$port --metrics "" --threads 1; }
start_server server.log

# A figure is a PNG, at least 300 x 200 pixels, and not one flat colour.
check_png() {
  /usr/bin/python3 - "$1" <<'PY'
import sys
import matplotlib.image as mpimg
path = sys.argv[1]
with open(path, "rb") as f:
    assert f.read(8) == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
img = mpimg.imread(path)
h, w = img.shape[:2]
assert w >= 300 and h >= 200, f"{path}: {w} x {h} pixels"
assert img[..., :3].std() > 0.02, f"{path}: blank"
PY
}

"$sim_exe" --server 127.0.0.1:$port --track "$track" --csv-dir flights --rollouts 64 --horizon-steps 10 >sim.txt 2>&1 ||
  { echo "FAIL: mppi-sim"; cat sim.txt; exit 1; }
log=$(ls flights/*.csv)
[[ -f ${log%.csv}.meta.json ]] || { echo "FAIL: no sidecar beside $log"; ls flights; exit 1; }
"$plot" flight "$log" --out figures >plot.txt 2>&1 || { echo "FAIL: mppi-plot flight"; cat plot.txt; exit 1; }
for kind in path speed commands timing; do
  f=figures/$(basename "${log%.csv}")-$kind.png
  [[ -f $f ]] || { echo "FAIL: $f not written"; cat plot.txt; exit 1; }
  check_png "$f" || { echo "FAIL: $f"; exit 1; }
done
# Without its sidecar a log still draws (no limits), over the track given.
cp "$log" bare.csv
"$plot" flight bare.csv --track "$track" >/dev/null 2>&1 || { echo "FAIL: a log without sidecar"; exit 1; }
check_png bare-commands.png

"$experiment_exe" --server 127.0.0.1:$port --runs 1 --parallel 1 --variants linear --track "$track" \
  --no-time-optimal --rollouts 64 --horizon-steps 10 --out experiment >experiment.txt 2>experiment.err ||
  { echo "FAIL: mppi-experiment"; cat experiment.err; exit 1; }
name=$(basename "$track" .json)
for f in experiment/$name-runs.png experiment/$name-speed.png experiment/solve-times.png; do
  [[ -f $f ]] || { echo "FAIL: the experiment did not draw $f"; cat experiment.err; exit 1; }
  check_png "$f" || { echo "FAIL: $f"; exit 1; }
done

# Bad input: a missing file, a CSV that is not a flight log.
if "$plot" flight missing.csv >bad.txt 2>&1; then echo "FAIL: a missing log passed"; exit 1; fi
grep -q "missing.csv does not exist" bad.txt || { echo "FAIL: unclear error"; cat bad.txt; exit 1; }
echo "a,b" > other.csv && echo "1,2" >> other.csv
if "$plot" flight other.csv >bad.txt 2>&1; then echo "FAIL: a foreign CSV passed"; exit 1; fi
grep -q "no column" bad.txt || { echo "FAIL: unclear error"; cat bad.txt; exit 1; }
if "$plot" experiment nowhere >bad.txt 2>&1; then echo "FAIL: a missing folder passed"; exit 1; fi
echo "PASS"
