#!/usr/bin/python3
"""Figures of an mppi-experiment run (thesis Fig. 5.5, 5.6, 5.8, 5.9), as PNG next to its tables.

  scripts/plot_experiment.py OUT_DIR [--dpi 110]

Reads OUT_DIR/paths.csv, references.csv and tracks/*.json (written by mppi-experiment) and writes
  OUT_DIR/<track>-runs.png        every run of the track over its waypoints and obstacles, one row
                                  per variant: top view and height over time (Fig. 5.6, 5.8)
  OUT_DIR/<track>-references.png  the primitives the database returns along the track, with the
                                  first primitive-guided run (Fig. 5.5)
Needs matplotlib from Debian (python3-matplotlib), hence /usr/bin/python3.
"""
import argparse
import csv
import json
import os
import sys
from collections import defaultdict

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle
except ImportError:
    sys.exit("plot_experiment.py: needs matplotlib (apt-get install -y python3-matplotlib)")

WAYPOINT_RADIUS_M = 0.5  # d_w of the default settings


def read_rows(path):
    if not os.path.exists(path):
        sys.exit(f"plot_experiment.py: {path} is missing (run mppi-experiment --out first)")
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def draw_track_top(ax, track):
    for o in track.get("obstacles", []):
        if o["shape"] in ("cylinder", "sphere"):
            ax.add_patch(Circle(o["center"][:2], o["radius"], color="0.55", alpha=0.8, zorder=1))
        elif o["shape"] == "box":
            (x0, y0, _), (x1, y1, _) = o["min"], o["max"]
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.55", alpha=0.8, zorder=1))
    for i, w in enumerate(track["waypoints"]):
        ax.add_patch(Circle(w[:2], WAYPOINT_RADIUS_M, color="tab:blue", alpha=0.25, zorder=2))
        ax.annotate(str(i), w[:2], fontsize=7, ha="center", va="center", zorder=5)
    ax.plot(*track["start"][:2], marker="s", color="black", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def plot_runs(out, name, track, by_variant):
    variants = list(by_variant)
    fig, axes = plt.subplots(len(variants), 2, figsize=(11, 4.2 * len(variants)), squeeze=False,
                             gridspec_kw={"width_ratios": [1.2, 1]})
    for row, variant in enumerate(variants):
        top, height = axes[row]
        draw_track_top(top, track)
        for run in by_variant[variant].values():
            t, x, y, z = zip(*run)
            top.plot(x, y, color="purple", alpha=0.25, linewidth=0.8, zorder=3)
            height.plot(t, z, color="purple", alpha=0.25, linewidth=0.8)
        for w in track["waypoints"]:
            height.axhline(w[2], color="tab:blue", alpha=0.15, linewidth=0.8)
        top.set_title(f"{name}: {variant}, {len(by_variant[variant])} runs (top view)")
        height.set_title("height; waypoint heights in blue")
        height.set_xlabel("t [s]")
        height.set_ylabel("z [m]")
    fig.tight_layout()
    path = os.path.join(out, f"{name}-runs.png")
    fig.savefig(path, dpi=ARGS.dpi)
    plt.close(fig)
    return path


def plot_references(out, name, track, references, flown):
    fig, ax = plt.subplots(figsize=(8, 7))
    draw_track_top(ax, track)
    cmap = plt.get_cmap("tab10")
    for i, (first, samples) in enumerate(sorted(references.items())):
        _, x, y = zip(*samples)
        ax.plot(x, y, color=cmap(i % 10), linewidth=1.6, alpha=0.8, zorder=4,
                label=f"w{first}-w{first + 2}" if i < 10 else None)
    if flown:
        _, x, y, _ = zip(*flown)
        ax.plot(x, y, color="black", linewidth=0.9, linestyle="--", zorder=6, label="flown (primitive, run 0)")
    ax.set_title(f"{name}: primitives retrieved for each waypoint triplet")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    path = os.path.join(out, f"{name}-references.png")
    fig.savefig(path, dpi=ARGS.dpi)
    plt.close(fig)
    return path


def main():
    paths = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))  # track -> variant -> run -> samples
    for r in read_rows(os.path.join(ARGS.out, "paths.csv")):
        paths[r["track"]][r["variant"]][r["run"]].append((float(r["t_s"]), float(r["x"]), float(r["y"]), float(r["z"])))
    references = defaultdict(lambda: defaultdict(list))  # track -> first waypoint -> samples
    ref_path = os.path.join(ARGS.out, "references.csv")
    if os.path.exists(ref_path):
        for r in read_rows(ref_path):
            references[r["track"]][int(r["first_waypoint"])].append((float(r["t_s"]), float(r["x"]), float(r["y"])))
    written = []
    for name, by_variant in paths.items():
        if ARGS.only and name not in ARGS.only:
            continue
        track_file = os.path.join(ARGS.out, "tracks", name + ".json")
        if not os.path.exists(track_file):
            print(f"plot_experiment.py: no {track_file}, skipping {name}", file=sys.stderr)
            continue
        with open(track_file) as f:
            track = json.load(f)
        written.append(plot_runs(ARGS.out, name, track, by_variant))
        if references.get(name):
            flown = by_variant.get("primitive", {}).get("0", [])
            written.append(plot_references(ARGS.out, name, track, references[name], flown))
    for w in written:
        print(w)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="the --out folder of mppi-experiment")
    parser.add_argument("--dpi", type=int, default=110)
    parser.add_argument("--only", nargs="*", help="tracks to draw (default: all)")
    ARGS = parser.parse_args()
    main()
