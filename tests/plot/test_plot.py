#!/usr/bin/env python3
"""`flexlab plot` on every shipped experiment (config/experiments/*.json: the thesis
reproductions and the live and rig presets): each is run (`flexlab run --out`), plotted,
and every SVG parsed.
Each chart must hold a curve for every run and column its layout names (the
experiment's "plots", else the joint angle and torque), and its drawing must be the
data: the highest and lowest point of each curve, mapped back through the chart's own
y tick labels, equal the extremes of that column in the run's CSV (after the layout's
"minus" column, scale and τ_e offset) to a thousandth of the axis range.

    test_plot.py <flexlab> <config dir> <work dir>
"""
import csv
import json
import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

flexlab, config, work = sys.argv[1:4]
NS = "{http://www.w3.org/2000/svg}"
failures = []


def fail(what):
    failures.append(what)
    print("FAIL", what)


def csv_column(path, name):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        i = header.index(name)
        return [float(row[i]) for row in r]


def y_axis(svg):
    """The y pixel → value map from the chart's horizontal grid lines and their labels."""
    axes = [g for g in svg.iter(NS + "g") if g.get("class") == "axes"][0]
    kids = list(axes)
    ticks = []
    for a, b in zip(kids, kids[1:]):
        if a.tag == NS + "line" and b.tag == NS + "text" and a.get("y1") == a.get("y2") and b.get("text-anchor") == "end":
            ticks.append((float(a.get("y1")), float(b.text)))
    (p0, v0), (p1, v1) = ticks[0], ticks[-1]
    return lambda p: v0 + (p - p0) * (v1 - v0) / (p1 - p0), abs(v1 - v0) * 1.25


names = sorted(n[:-5] for n in os.listdir(os.path.join(config, "experiments")) if n.endswith(".json"))
charts = curves = 0
for name in names:
    out = os.path.join(work, name)
    subprocess.run([flexlab, "run", name, "--config-dir", config, "--out", out], check=True, stdout=subprocess.DEVNULL)
    written = subprocess.run([flexlab, "plot", out], check=True, capture_output=True, text=True).stdout.split()
    svgs = sorted(w for w in written if w.endswith(".svg"))
    summary = json.load(open(os.path.join(out, f"{name}_summary.json")))
    labels = [r["run"] for r in summary["runs"]]
    plots = summary.get("plots") or []
    if not svgs:
        fail(f"{name}: no SVG written")
        continue
    if plots and len(svgs) != len(plots):
        fail(f"{name}: {len(svgs)} SVGs for {len(plots)} plots")
    for k, path in enumerate(svgs):
        svg = ET.parse(path).getroot()
        lines = {}
        for p in svg.iter(NS + "polyline"):
            pts = [tuple(map(float, xy.split(","))) for xy in p.get("points").split()]
            lines.setdefault((p.get("data-run"), p.get("data-column")), []).extend(pts)
        if plots:
            layout = plots[k]
            minus = layout.get("minus", "")
            want = {(r, c + (f" - {minus}" if minus else "")) for r in (layout["runs"] or labels) for c in layout["columns"]}
            scale, offset = layout["scale"], summary["equilibrium_torque"][0] if layout["minus_equilibrium_torque"] else 0.0
        else:  # the documented default: the joint angle [deg] (or a cable robot's pose [mm]), the torque [N·m]
            want, offset, minus = set(lines), 0.0, ""
            columns = {c for _, c in lines}
            scale = 180 / math.pi if "true.q" in columns else 1000.0 if "true.x" in columns else 1.0
            if not want:
                fail(f"{path}: no curve")
        if set(lines) != want:
            fail(f"{path}: curves {sorted(lines)} but the layout names {sorted(want)}")
        value, span = y_axis(svg)
        for (run, column), pts in lines.items():
            if len(pts) < 2:
                fail(f"{path}: {run} {column} has {len(pts)} points")
            csv_file = os.path.join(out, f"{name}_{run}.csv")
            values = csv_column(csv_file, column.split(" - ")[0])
            subtract = csv_column(csv_file, minus) if minus else [0.0] * len(values)
            data = [(v - m) * scale - offset for v, m in zip(values, subtract) if math.isfinite(v - m)]
            drawn_hi, drawn_lo = value(min(y for _, y in pts)), value(max(y for _, y in pts))
            tol = 1e-3 * span
            if abs(drawn_hi - max(data)) > tol or abs(drawn_lo - min(data)) > tol:
                fail(f"{path}: {run} {column} drawn {drawn_lo:.6g} … {drawn_hi:.6g}, the CSV {min(data):.6g} … {max(data):.6g}")
            curves += 1
        charts += 1
print(f"test_plot: {len(names)} experiments, {charts} charts, {curves} curves checked against their CSVs")
if failures:
    print(f"test_plot: {len(failures)} failures")
    sys.exit(1)
