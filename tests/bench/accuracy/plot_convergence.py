#!/usr/bin/python3
"""Error against samples per pixel, for the thickness model and the model before it.

    python3 tests/bench/accuracy/plot_convergence.py OUTDIR

reads OUTDIR/sweep.csv of a sweep run with both models and no interleaving, e.g.

    build/tests/bench/ssdo_accuracy_sweep --out OUTDIR --estimators SSDO --interleave 1 \\
        --blur 0 --samples 16,64,256 --steps 4,16 --thickness 0,1 --runs 1 --embree-max 0

(family "SSDO": --thickness auto; "SSDO-t1": every surface 1 thick = range_check·r at
r = 1, the model before issue 23), and writes OUTDIR/convergence.png and
OUTDIR/convergence.md: SSAO RMSE of the built-in scenes (mean, against the Embree
reference) and of each Cycles fixture (against Cycles' AO pass) as the samples and the
line steps grow. An estimator that converges falls (or stays) as it goes right; the
model before rose with the line steps.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FIXTURES = {"cycles_fixture": "spheres.exr (Cycles AO)", "cycles_fence": "fence.exr (Cycles AO)"}
MODELS = {"SSDO": ("thickness auto", "#1f77b4"), "SSDO-t1": ("every surface r thick (before)", "#d62728")}


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    with open(os.path.join(out, "sweep.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["family"] in MODELS and r["interleave"] == "1"]
    if not rows:
        sys.exit("plot_convergence: no SSDO / SSDO-t1 rows at interleave 1 in sweep.csv")
    panels = [("built-in scenes (mean, Embree 1024 spp)", lambda t: t not in FIXTURES)]
    panels += [(label, (lambda name: (lambda t: t == name))(name)) for name, label in FIXTURES.items()
               if any(r["target"] == name for r in rows)]
    steps = sorted({int(r["line_steps"]) for r in rows})
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.4), squeeze=False)
    md = ["| frames | model | K | " + " | ".join(f"N {n}" for n in sorted({int(r['spp']) for r in rows})) + " |"]
    md.append("|---|---|---|" + "---|" * len({r["spp"] for r in rows}))
    for ax, (title, pick) in zip(axes[0], panels):
        for fam, (label, color) in MODELS.items():
            for k, ls in zip(steps, ("-", "--", ":", "-.")):
                pts = {}
                for r in rows:
                    if r["family"] == fam and int(r["line_steps"]) == k and pick(r["target"]):
                        pts.setdefault(int(r["spp"]), []).append(float(r["ao_rmse"]))
                if not pts:
                    continue
                xs = sorted(pts)
                ys = [sum(pts[x]) / len(pts[x]) for x in xs]
                ax.plot(xs, ys, ls, marker="o", color=color, label=f"{label}, K = {k}")
                md.append(f"| {title} | {label} | {k} | " + " | ".join(f"{y:.4f}" for y in ys) + " |")
        ax.set_xscale("log", base=2)
        ax.set_xlabel("directions per pixel N (no interleave, no blur)")
        ax.set_ylabel("SSAO RMSE (interior pixels)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7.5)
    fig.suptitle("ssdo: convergence with samples (N) and line steps (K), thickness model vs the model before")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "convergence.png"), dpi=100)
    with open(os.path.join(out, "convergence.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
