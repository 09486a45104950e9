#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Pareto plot, Markdown table and default choice from an accuracy sweep.

usage: /usr/bin/python3 tests/bench/accuracy/plot_pareto.py OUTDIR [--budget-ms 1000] [--tolerance 0.10]

Reads OUTDIR/sweep.csv (accuracy_sweep.cpp), writes OUTDIR/pareto.png, OUTDIR/table.md and
OUTDIR/summary.json. Needs numpy and matplotlib (Debian: python3-matplotlib).

Aggregation: a setting's time per frame and errors are the means over the built-in scenes
(640x360 by default, against the Embree reference); the Cycles fixture (320x240, against
Cycles' passes) is reported beside them and plotted in its own panel.

The default rule (stated in docs/accuracy.md): among the screen-space settings (SSDO,
GTAO, Bitmask) whose mean time per frame is at most the budget, take the best (lowest)
mean SSAO RMSE E*, then the cheapest setting whose SSAO RMSE is at most (1 + tolerance)·E*.
The same rule is applied within SSDO alone with every layer at once (SSAO, SSDO_direct and
SSDO_indirect each within (1 + tolerance) of the best of that layer under the budget),
since the default estimator has to produce all three — and with the SSAO RMSE against
Cycles' AO pass on the fixture as a fourth column, since users judge the result next to a
real renderer's pass (DEFAULT_LAYERS).

A sweep of your own shot (accuracy_sweep --shot: target "shot", against the renderer's own
passes in the file) is plotted alone: time and error of that frame, the rule over the
layers it has a reference for, and SSAO 1 - SSIM against time in the second panel.
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FIXTURE = "cycles_fixture"
FENCE = "cycles_fence"  # the thin-occluder fixture fence.exr; its columns are "fence_*"
FIXTURES = (FIXTURE, FENCE)
SHOT = "shot"
SCREEN = ("SSDO", "GTAO", "Bitmask")
STYLE = {
    "SSDO": dict(marker="o", color="#1f77b4", label="SSDO (Ritschel 2009)"),
    "GTAO": dict(marker="s", color="#ff7f0e", label="GTAO (Jimenez 2016)"),
    "Bitmask": dict(marker="^", color="#2ca02c", label="Visibility bitmask (Therrien 2023)"),
    "Peel-layer": dict(marker="D", color="#9467bd", label="SSDO + peel, first layer"),
    "Peel-2layers": dict(marker="P", color="#8c564b", label="SSDO + peel, 2 layers"),
    "Peel-mesh": dict(marker="X", color="#e377c2", label="SSDO + peel, mesh"),
    "Embree": dict(marker="*", color="#d62728", label="Embree brute force, 1-256 spp"),
}
LAYERS = ("ao", "direct", "indirect")
# The columns the default must be within tolerance of the best in: every layer against the
# Embree reference, and SSAO against Cycles' AO pass on both fixtures ("fx_ao": spheres,
# "fence_ao": fence).
DEFAULT_LAYERS = LAYERS + ("fx_ao", "fence_ao")


def num(v):
    return float(v) if v not in ("", None) else math.nan


def load(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def key_of(r):
    return (r["family"], int(r["samples"]), int(r["interleave"]), int(r["line_steps"]), int(r["blur"]))


def label_of(k):
    fam, n, m, steps, blur = k
    if fam == "Embree":
        return f"{n} spp"
    if fam.startswith("Peel"):
        return f"N{n} M{m}"
    return f"N{n} M{m} K{steps}" + (" blur" if blur else "")


def work_per_pixel(k, spp):
    """Point tests (screen space) or rays (peel, Embree) per pixel."""
    fam, n, m, steps, blur = k
    if fam == "SSDO":
        return spp * steps
    if fam in ("GTAO", "Bitmask"):
        return 2 * spp * steps
    return spp


def aggregate(rows):
    by = {}
    for r in rows:
        by.setdefault(key_of(r), []).append(r)
    out = []
    for k, rs in by.items():
        scenes = [r for r in rs if r["target"] not in FIXTURES]
        fixture = [r for r in rs if r["target"] == FIXTURE]
        fence = [r for r in rs if r["target"] == FENCE]
        a = {"key": k, "family": k[0], "label": label_of(k), "spp": int(rs[0]["spp"])}
        a["work"] = work_per_pixel(k, a["spp"])
        if scenes:
            n = len(scenes)
            a["scenes"] = n
            a["time_ms"] = sum(num(r["time_ms"]) for r in scenes) / n
            a["cpu_ms"] = sum(num(r.get("cpu_ms", "")) for r in scenes) / n
            a["heap_mb"] = max(num(r["heap_peak_mb"]) for r in scenes)
            for layer in LAYERS:
                for m in ("rmse", "mae", "dssim"):
                    vals = [num(r[f"{layer}_{m}"]) for r in scenes]
                    a[f"{layer}_{m}"] = sum(vals) / n if all(not math.isnan(v) for v in vals) else math.nan
            a["per_scene"] = {r["target"]: {"time_ms": num(r["time_ms"]), "ao_rmse": num(r["ao_rmse"])} for r in scenes}
        if fixture:
            f = fixture[0]
            a["fx_time_ms"] = num(f["time_ms"])
            for layer in LAYERS:
                a[f"fx_{layer}_rmse"] = num(f[f"{layer}_rmse"])
                a[f"fx_{layer}_dssim"] = num(f[f"{layer}_dssim"])
        if fence:
            f = fence[0]
            a["fence_time_ms"] = num(f["time_ms"])
            for layer in LAYERS:
                a[f"fence_{layer}_rmse"] = num(f[f"{layer}_rmse"])
        out.append(a)
    return out


def pareto(points, x, y):
    """Points not dominated in (x, y), both lower-is-better, sorted by x."""
    pts = sorted((p for p in points if not math.isnan(p.get(x, math.nan)) and not math.isnan(p.get(y, math.nan))),
                 key=lambda p: (p[x], p[y]))
    front, best = [], math.inf
    for p in pts:
        if p[y] < best:
            front.append(p)
            best = p[y]
    return front


def choose(cands, budget_ms, tol, layers, clock="time_ms"):
    under = [c for c in cands if c.get(clock, math.inf) <= budget_ms]
    if not under:
        return None, {}
    best = {}
    for layer in layers:
        vals = [c[f"{layer}_rmse"] for c in under if not math.isnan(c.get(f"{layer}_rmse", math.nan))]
        best[layer] = min(vals) if vals else math.nan
    ok = [c for c in under if all(c.get(f"{l}_rmse", math.nan) <= (1 + tol) * best[l] for l in layers)]
    return (min(ok, key=lambda c: c[clock]) if ok else None), best


def fmt(v, d=4):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{v:.{d}f}"


def settings_text(c):
    fam, n, m, steps, blur = c["key"]
    est = {"SSDO": "SSDO", "GTAO": "GTAO", "Bitmask": "Bitmask"}.get(fam, fam)
    s = f"estimator={est} samples={n} interleave={m} line_steps={steps} blur={'true' if blur else 'false'}"
    if blur and m == 1:
        s += " blur_radius=1"
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir")
    ap.add_argument("--budget-ms", type=float, default=1000.0, help="time budget per frame (default 1000)")
    ap.add_argument("--tolerance", type=float, default=0.10, help="relative error tolerance (default 0.10)")
    args = ap.parse_args()
    out = args.outdir
    rows = load(os.path.join(out, "sweep.csv"))
    if not rows:
        sys.exit("plot_pareto: empty sweep.csv")
    agg = aggregate(rows)
    width, height = rows[0]["width"], rows[0]["height"]
    fx_rows = [r for r in rows if r["target"] == FIXTURE]
    fx_size = f"{fx_rows[0]['width']}x{fx_rows[0]['height']}" if fx_rows else "–"
    machine = {}
    mpath = os.path.join(out, "machine.txt")
    if os.path.exists(mpath):
        for line in open(mpath):
            if ":" in line:
                k, v = line.split(":", 1)
                machine[k.strip()] = v.strip()
    runinfo = open(os.path.join(out, "run.txt")).read().strip() if os.path.exists(os.path.join(out, "run.txt")) else ""
    run_kv = dict(kv.split("=", 1) for kv in (runinfo.splitlines()[-1].split() if runinfo else []) if "=" in kv)
    shot_mode = any(r["target"] == SHOT for r in rows)
    # The columns a run has (a sweep with --no-fixture has no fixture column).
    default_layers = tuple(l for l in DEFAULT_LAYERS if any(not math.isnan(a.get(f"{l}_rmse", math.nan)) for a in agg))
    if shot_mode:
        # The layers the shot has a reference pass for (SSAO always).
        default_layers = tuple(l for l in LAYERS if any(not math.isnan(num(r[f"{l}_rmse"])) for r in rows))

    scene_pts = [a for a in agg if "time_ms" in a]
    screen = [a for a in scene_pts if a["family"] in SCREEN]
    ssdo = [a for a in scene_pts if a["family"] == "SSDO"]
    embree = sorted([a for a in scene_pts if a["family"] == "Embree"], key=lambda a: a["spp"])
    front = pareto(scene_pts, "time_ms", "ao_rmse")
    front_screen = pareto(screen, "time_ms", "ao_rmse")
    chosen_ao, best_ao = choose(screen, args.budget_ms, args.tolerance, ("ao",))
    chosen_all, best_all = choose(ssdo, args.budget_ms, args.tolerance, default_layers)
    # The same rules on CPU time (all threads of the process), which other processes' load
    # does not inflate: a budget of budget_ms per core.
    ncores = int(machine.get("nproc", "2") or 2)
    cpu_budget = args.budget_ms * ncores
    chosen_ao_cpu, _ = choose(screen, cpu_budget, args.tolerance, ("ao",), "cpu_ms")
    chosen_all_cpu, _ = choose(ssdo, cpu_budget, args.tolerance, default_layers, "cpu_ms")
    # The library's defaults, as the sweep recorded them (Settings{}: samples, interleave,
    # line steps, blur); older runs without the record had N64 M2 K4 blur.
    dk = run_kv.get("default", "SSDO:64:2:4:1").split(":")
    default_key = (dk[0], int(dk[1]), int(dk[2]), int(dk[3]), int(dk[4]))
    default_label = f"N{dk[1]} M{dk[2]} K{dk[3]}" + (" blur" if dk[4] == "1" else "")
    default = next((a for a in scene_pts if a["key"] == default_key), None)

    # ---------------- plot ----------------
    fig, axes = plt.subplots(1, 2, figsize=(14, 6.2))
    ax = axes[0]
    for fam, st in STYLE.items():
        pts = [a for a in scene_pts if a["family"] == fam]
        if not pts:
            continue
        if fam == "Embree":
            ax.plot([p["time_ms"] for p in pts], [p["ao_rmse"] for p in pts], color=st["color"], lw=1, alpha=0.6)
            for p in pts:
                ax.annotate(str(p["spp"]), (p["time_ms"], p["ao_rmse"]), textcoords="offset points", xytext=(4, 3),
                            fontsize=7, color=st["color"])
        ax.scatter([p["time_ms"] for p in pts], [p["ao_rmse"] for p in pts], marker=st["marker"], color=st["color"],
                   s=70 if fam == "Embree" else 28, alpha=0.85, label=st["label"], edgecolors="none")
    ax.step([p["time_ms"] for p in front], [p["ao_rmse"] for p in front], where="post", color="black", lw=1.2,
            ls="--", label="Pareto front, all methods")
    ax.step([p["time_ms"] for p in front_screen], [p["ao_rmse"] for p in front_screen], where="post",
            color="#1f77b4", lw=1.6, ls="-", alpha=0.6, label="Pareto front, screen space only")
    ax.axvline(args.budget_ms, color="grey", lw=0.8, ls=":")
    if default:
        ax.scatter([default["time_ms"]], [default["ao_rmse"]], s=220, facecolors="none", edgecolors="black", lw=1.5,
                   label=f"current default ({default_label})")
    if chosen_ao:
        ax.scatter([chosen_ao["time_ms"]], [chosen_ao["ao_rmse"]], s=320, facecolors="none", edgecolors="red", lw=2,
                   label=f"rule, SSAO: {chosen_ao['family']} {chosen_ao['label']}")
    if chosen_all and chosen_all is not chosen_ao:
        ax.scatter([chosen_all["time_ms"]], [chosen_all["ao_rmse"]], s=320, facecolors="none", edgecolors="orange",
                   lw=2, label=f"rule, all layers: SSDO {chosen_all['label']}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    if shot_mode:
        ax.set_xlabel(f"time per frame, ms ({width}x{height}; {machine.get('nproc', '?')} cores)")
        ax.set_ylabel(f"SSAO RMSE vs the shot's {run_kv.get('ref_ao', 'AO')} pass (interior pixels)")
        ax.set_title(f"Your shot {os.path.basename(run_kv.get('shot', '?'))}, radius {run_kv.get('radius', '?')}")
    else:
        ax.set_xlabel(f"time per frame, ms ({width}x{height}, mean of the built-in scenes; "
                      f"{machine.get('nproc', '?')} cores)")
        ax.set_ylabel("SSAO RMSE vs Embree 1024 spp (interior pixels)")
        names = sorted({r["target"] for r in rows if r["target"] not in FIXTURES + (SHOT,)})
        ax.set_title("Built-in scenes (" + ", ".join(names) + ")")
    ax.grid(True, which="both", alpha=0.25)
    ax.annotate(f"budget {args.budget_ms:.0f} ms", (args.budget_ms, ax.get_ylim()[0]), textcoords="offset points",
                xytext=(3, 5), fontsize=8, color="grey")
    ax.legend(fontsize=7.5, loc="upper right", framealpha=0.9)

    ax = axes[1]
    # The fixture's SSAO against Cycles' AO pass; for a shot, the same frame's structure
    # (SSAO 1 - SSIM) against time.
    px, py = ("time_ms", "ao_dssim") if shot_mode else ("fx_time_ms", "fx_ao_rmse")
    fx_pts = [a for a in agg if px in a and not math.isnan(a.get(py, math.nan))]
    for fam, st in STYLE.items():
        pts = [a for a in fx_pts if a["family"] == fam]
        if pts:
            ax.scatter([p[px] for p in pts], [p[py] for p in pts], marker=st["marker"],
                       color=st["color"], s=28, alpha=0.85, label=st["label"], edgecolors="none")
    fx_front = pareto([dict(p, x=p[px], y=p[py]) for p in fx_pts], "x", "y")
    ax.step([p["x"] for p in fx_front], [p["y"] for p in fx_front], where="post", color="black", lw=1.2, ls="--",
            label="Pareto front")
    for c, col in ((default, "black"), (chosen_ao, "red")):
        if c and px in c:
            ax.scatter([c[px]], [c[py]], s=260, facecolors="none", edgecolors=col, lw=1.8)
    if not shot_mode:  # the fence fixture: the same markers, hollow
        fe_pts = [a for a in agg if "fence_time_ms" in a and not math.isnan(a.get("fence_ao_rmse", math.nan))]
        for fam, st in STYLE.items():
            pts = [a for a in fe_pts if a["family"] == fam]
            if pts:
                ax.scatter([p["fence_time_ms"] for p in pts], [p["fence_ao_rmse"] for p in pts], marker=st["marker"],
                           facecolors="none", edgecolors=st["color"], s=28, alpha=0.85, lw=1)
        if fe_pts:
            ax.scatter([], [], marker="o", facecolors="none", edgecolors="grey", s=28, label="hollow: fence.exr")
    ax.set_xscale("log")
    ax.set_yscale("log")
    if shot_mode:
        ax.set_xlabel(f"time per frame, ms ({width}x{height})")
        ax.set_ylabel(f"SSAO 1 - SSIM vs the shot's {run_kv.get('ref_ao', 'AO')} pass (interior pixels)")
        ax.set_title("The same shot: structure (1 - SSIM) against time")
    else:
        ax.set_xlabel(f"time per frame, ms ({fx_size})")
        ax.set_ylabel("SSAO RMSE vs Cycles' AO pass (interior pixels)")
        ax.set_title("Cycles fixtures spheres.exr (filled), fence.exr (hollow)")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7.5, loc="upper right", framealpha=0.9)
    fig.suptitle("ssdo: accuracy vs time (log-log; lower left is better)", fontsize=12)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pareto.png"), dpi=110)

    # ---------------- table ----------------
    L = []
    L.append(f"Machine: {machine.get('cpu', '?')}, {machine.get('nproc', '?')} cores, {machine.get('memory', '?')}; "
             f"load average {machine.get('loadavg before', '?')} before, {machine.get('loadavg after', '?')} after; "
             f"sweep wall time {machine.get('wall seconds', '?')} s.  ")
    if shot_mode:
        refs = ", ".join(f"{l} against {run_kv[k]}" for l, k in (("SSAO", "ref_ao"), ("SSDO_direct", "ref_direct"),
                                                                 ("SSDO_indirect", "ref_indirect")) if run_kv.get(k))
        L.append(f"Frame: your shot {run_kv.get('shot', '?')} {width}x{height}, radius {run_kv.get('radius', '?')}; "
                 f"errors over its interior pixels: {refs}. "
                 f"Time: median of the runs, all cores. Heap: peak operator-new bytes during the call.  ")
    else:
        L.append(f"Frames: built-in scenes {width}x{height} (mean of {scene_pts[0].get('scenes', '?')}), fixture {fx_size}. "
                 f"Time: median of the runs, all cores. Heap: peak operator-new bytes during the call.  ")
    if runinfo:
        L.append(f"Run: `{runinfo.splitlines()[-1]}`")
    L.append("")
    hdr = ("| family | setting | work/px | time ms | CPU ms | heap MB | SSAO RMSE | SSAO MAE | SSAO 1−SSIM | direct RMSE "
           "| indirect RMSE | Cycles AO RMSE | Cycles DiffDir RMSE | Cycles DiffInd RMSE | fence AO RMSE |")
    sep = "|" + "---|" * 15
    if shot_mode:  # no fixture columns
        hdr = hdr[:hdr.index("| Cycles AO RMSE")] + "|"
        sep = "|" + "---|" * 11

    def line(a):
        s = (f"| {a['family']} | {a['label']} | {a['work']} | {fmt(a['time_ms'], 1)} | {fmt(a.get('cpu_ms'), 0)} "
             f"| {fmt(a['heap_mb'], 1)} "
             f"| {fmt(a['ao_rmse'])} | {fmt(a['ao_mae'])} | {fmt(a['ao_dssim'])} | {fmt(a['direct_rmse'])} "
             f"| {fmt(a['indirect_rmse'])} |")
        if not shot_mode:
            s += (f" {fmt(a.get('fx_ao_rmse'))} | {fmt(a.get('fx_direct_rmse'))} | {fmt(a.get('fx_indirect_rmse'))} "
                  f"| {fmt(a.get('fence_ao_rmse'))} |")
        return s

    def section(title, rows):
        L.extend([f"#### {title}", "", hdr, sep] + [line(a) for a in rows] + [""])

    section("The Pareto front of the screen-space estimators ("
            + ("your shot" if shot_mode else "built-in scenes") + ": SSAO RMSE against time)", front_screen)
    section("The Pareto front of all methods (with the depth peel and Embree, which need more than the AOVs)", front)
    best = []
    for fam in STYLE:
        pts = [a for a in scene_pts if a["family"] == fam and a["time_ms"] <= args.budget_ms]
        if pts:
            best.append(min(pts, key=lambda a: a["ao_rmse"]))
    if default:
        best.append(dict(default, family="SSDO (default)"))
    section(f"Best SSAO of each family within {args.budget_ms:.0f} ms, and the current default", best)
    if embree:
        section("Embree brute-force ray tracing against the 1024-spp reference", embree)
    L.append("#### The default by the rule")
    L.append("")
    tol = int(round(args.tolerance * 100))
    if chosen_ao:
        L.append(f"- SSAO, all screen-space estimators: best SSAO RMSE within {args.budget_ms:.0f} ms is "
                 f"{fmt(best_ao['ao'])}; the cheapest setting within {tol} % of it is **{chosen_ao['family']} "
                 f"{chosen_ao['label']}** (`{settings_text(chosen_ao)}`): {fmt(chosen_ao['time_ms'], 1)} ms, SSAO RMSE "
                 f"{fmt(chosen_ao['ao_rmse'])}"
                 + ("." if shot_mode else f", Cycles AO RMSE {fmt(chosen_ao.get('fx_ao_rmse'))}."))
    if chosen_all and shot_mode:
        names = {"ao": "SSAO", "direct": "SSDO_direct", "indirect": "SSDO_indirect"}
        L.append(f"- Every layer the shot has a reference for, SSDO: best within {args.budget_ms:.0f} ms "
                 + ", ".join(f"{names[l]} {fmt(best_all[l])}" for l in default_layers)
                 + f"; the cheapest SSDO setting within {tol} % of each is **{chosen_all['label']}** "
                 f"(`{settings_text(chosen_all)}`): {fmt(chosen_all['time_ms'], 1)} ms, RMSE "
                 + " / ".join(fmt(chosen_all[f"{l}_rmse"]) for l in default_layers) + ".")
    elif chosen_all:
        L.append(f"- All three layers and Cycles' AO, SSDO: best within {args.budget_ms:.0f} ms SSAO "
                 f"{fmt(best_all['ao'])}, direct {fmt(best_all['direct'])}, indirect {fmt(best_all['indirect'])}, "
                 f"Cycles AO {fmt(best_all.get('fx_ao'))}, fence AO {fmt(best_all.get('fence_ao'))}; the cheapest SSDO "
                 f"setting within {tol} % of each is "
                 f"**{chosen_all['label']}** (`{settings_text(chosen_all)}`): {fmt(chosen_all['time_ms'], 1)} ms, RMSE "
                 f"{fmt(chosen_all['ao_rmse'])} / {fmt(chosen_all['direct_rmse'])} / "
                 f"{fmt(chosen_all['indirect_rmse'])} / {fmt(chosen_all.get('fx_ao_rmse'))} / "
                 f"{fmt(chosen_all.get('fence_ao_rmse'))}.")
    all_name = "every layer with a reference, SSDO" if shot_mode else "all layers and Cycles' AO, SSDO"
    for name, c in (("SSAO", chosen_ao_cpu), (all_name, chosen_all_cpu)):
        if c:
            L.append(f"- The same rule ({name}) on CPU time, {cpu_budget:.0f} core-ms per frame (other processes' "
                     f"load does not inflate it): **{c['family']} {c['label']}**, {fmt(c['cpu_ms'], 1)} core-ms, "
                     f"SSAO RMSE {fmt(c['ao_rmse'])}.")
    if default:
        L.append(f"- Current default (SSDO {default_label}): {fmt(default['time_ms'], 1)} ms, RMSE "
                 f"{fmt(default['ao_rmse'])} / {fmt(default['direct_rmse'])} / {fmt(default['indirect_rmse'])}"
                 + ("." if shot_mode else f", Cycles AO RMSE {fmt(default.get('fx_ao_rmse'))}."))
    cross = None
    if embree and front:
        # The cheapest Embree row that beats every screen-space setting's SSAO error.
        best_screen = min(a["ao_rmse"] for a in screen) if screen else math.nan
        cross = next((e for e in embree if e["ao_rmse"] < best_screen), None)
        if cross:
            L.append(f"- Ray tracing overtakes screen space at {cross['spp']} spp: {fmt(cross['time_ms'], 1)} ms for "
                     f"SSAO RMSE {fmt(cross['ao_rmse'])} (the best screen-space setting reaches {fmt(best_screen)}).")
        else:
            L.append(f"- No Embree row up to {embree[-1]['spp']} spp beats the best screen-space SSAO RMSE "
                     f"({fmt(best_screen)}).")
    table = "\n".join(L) + "\n"
    with open(os.path.join(out, "table.md"), "w") as f:
        f.write(table)

    def brief(c):
        if not c:
            return None
        return ({k: c.get(k) for k in ("family", "label", "time_ms", "cpu_ms", "heap_mb", "ao_rmse", "direct_rmse", "indirect_rmse",
                                      "fx_ao_rmse", "fx_direct_rmse", "fx_indirect_rmse", "fence_ao_rmse")}
                | {"settings": settings_text(c)})

    summary = {
        "budget_ms": args.budget_ms,
        "tolerance": args.tolerance,
        "rule_ssao": brief(chosen_ao),
        "rule_all_layers_ssdo": brief(chosen_all),
        "rule_ssao_cpu": brief(chosen_ao_cpu),
        "rule_all_layers_ssdo_cpu": brief(chosen_all_cpu),
        "current_default": brief(default),
        "embree_crossover": brief(cross) if cross else None,
        "front": [brief(a) for a in front],
        "front_screen": [brief(a) for a in front_screen],
    }
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print(table)


if __name__ == "__main__":
    main()
