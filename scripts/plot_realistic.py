#!/usr/bin/python3
"""Figures of scripts/realistic_experiments.sh's output (issue 13), as PNG next to its tables.

  scripts/plot_realistic.py OUT_DIR [--dpi 110]

One figure per part found in OUT_DIR (table58, table58-close, latency, robustness, guided): each configuration's
lap times as a box over its runs, with its success rate written above, and for table58 the
distance to the reference (mean and max) against the reference speed.
"""
import argparse
import csv
import glob
import os
import re
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_realistic.py: needs matplotlib (apt-get install -y python3-matplotlib)")

PARTS = {
    "table58": ("t58-n",),
    "table58-close": ("t58c-n",),
    "latency": ("lat-",),
    "robustness": ("baseline", "mass-", "drag-", "wind-", "noise-"),
    "guided": ("x500-", "thesis-realistic-"),
}


def runs_of(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--dpi", type=int, default=110)
    args = ap.parse_args()
    configs = sorted(os.path.basename(os.path.dirname(p)) for p in glob.glob(os.path.join(args.out, "*", "runs.csv")))
    if not configs:
        sys.exit(f"plot_realistic.py: no */runs.csv under {args.out}")
    for part, prefixes in PARTS.items():
        names = [c for c in configs if c.startswith(prefixes)]
        is_table58 = part.startswith("table58")
        sweep_name = prefixes[0] + r"(\d+)"  # a table58 part's sweep configurations, by n_steps
        if is_table58:  # the sweep by falling n_steps, then n_steps 80's variants (no leash, limited accel, tracks)
            names.sort(key=lambda c: (not re.fullmatch(sweep_name, c), -int(re.match(sweep_name, c).group(1)), c))
        if not names:
            continue
        data = {c: runs_of(os.path.join(args.out, c, "runs.csv")) for c in names}
        fig, axes = plt.subplots(1, 2 if is_table58 else 1, figsize=(12 if is_table58 else 9, 4.5))
        ax = axes[0] if is_table58 else axes
        ax.boxplot([[float(r["time_s"]) for r in data[c]] for c in names], labels=names)
        for i, c in enumerate(names, start=1):
            ok = sum(r["success"] == "1" for r in data[c])
            ax.annotate(f"{100 * ok / len(data[c]):.0f} %", (i, ax.get_ylim()[1]), ha="center", va="bottom", fontsize=8)
        ax.set_ylabel("lap time [s]")
        ax.set_title(f"{part}: lap time per configuration (success above)", pad=14)
        ax.tick_params(axis="x", rotation=30, labelsize=8)
        if is_table58:
            def series(group):
                return ([sum(float(r["speed_mean_m_s"]) for r in data[c]) / len(data[c]) for c in group],
                        [sum(float(r["reference_distance_mean_m"]) for r in data[c]) / len(data[c]) for c in group],
                        [max(float(r["reference_distance_max_m"]) for r in data[c]) for c in group])
            sweep = [c for c in names if re.fullmatch(sweep_name, c)]
            limited = [c for c in names if c not in sweep]
            speeds, mean, peak = series(sweep)
            axes[1].plot(speeds, mean, "o-", label="d_ref mean")
            axes[1].plot(speeds, peak, "s--", label="d_ref max")
            if limited:
                speeds, mean, peak = series(limited)
                axes[1].plot(speeds, mean, "o", mfc="none", label="d_ref mean, n_steps 80 variants")
                axes[1].plot(speeds, peak, "s", mfc="none", label="d_ref max, n_steps 80 variants")
                for x, y, c in zip(speeds, peak, limited):
                    tag = c.split("-")[-1]
                    if "-eval-" in c:
                        label = "eval-" + tag
                    else:
                        label = "no leash" if tag == "free" else "no leash, " + tag.replace("a", "") + " m/s²"
                    axes[1].annotate(label, (x, y), fontsize=7, textcoords="offset points", xytext=(4, 4))
            axes[1].axhline(1.0, color="grey", lw=0.8, ls=":")
            axes[1].set_xlabel("mean speed [m/s]")
            axes[1].set_ylabel("distance to the reference [m]")
            axes[1].legend()
            axes[1].set_title("Table 5.8: distance to the reference")
        fig.tight_layout()
        path = os.path.join(args.out, f"{part}.png")
        fig.savefig(path, dpi=args.dpi)
        plt.close(fig)
        print(path)


if __name__ == "__main__":
    main()
