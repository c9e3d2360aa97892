#!/usr/bin/env python3
"""accuracy_report.py: the text side of tools/accuracy-bench (standard library only).

  floor --road A -o FLOOR.json SPECTRAL.txt...   wim-sim spectral tables -> wim-floor/1 JSON
  unit-factor SITE.yaml OUT.yaml                 the same site file with every load factor 1
                                                 and no heavy-vehicle term (modes and speed
                                                 factor kept)
  doc --work DIR --methods "area seed001 peak" --md OUT.md --svg OUT.svg --command CMD
                                                 wim-accuracy JSON/CSV -> docs/accuracy.md + SVG
"""
import argparse
import csv
import datetime
import json
import math
import os
import platform
import re
import subprocess
import sys

# ---------------------------------------------------------------- floor


SPECTRAL_FIELDS = {"rel": "sigma/st", "joint_rel": "joint/st", "joint_kn": "joint_kn",
                   "static_kn": "static_kn", "sigma_kn": "sigma_kn"}


def parse_spectral(path):
    """One `wim-sim spectral` table (or one per payload point, --payload-points): vehicle name,
    {payload fraction or None: {speed: row}} with row = {"axle": {field: [per axle]},
    "gross": {field: value}} for the fields of SPECTRAL_FIELDS. Columns by the header line;
    tables from before the joint/st column give no joint terms (None), tables without a payload
    column the key None. The σ is of the load averaged over the axle's time on the joint if the
    first comment line says so, of the instantaneous load if it says "(instantaneous)", unknown
    (older tables) otherwise: windowed is True, False or None."""
    vehicle, tables, cols, windowed = None, {}, None, None
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                if not vehicle:
                    windowed = (True if "time on the joint" in line
                                else False if "(instantaneous)" in line else None)
                vehicle = vehicle or line[1:].strip().split(",")[0].strip()
                continue
            p = line.split()
            if p and p[0] == "speed_kmh":
                cols = {name: i for i, name in enumerate(p)}
                continue
            if not cols or len(p) != len(cols):
                continue
            v = float(p[0])
            frac = float(p[cols["payload"]]) if "payload" in cols else None
            row = tables.setdefault(frac, {}).setdefault(
                v, {"axle": {k: [] for k in SPECTRAL_FIELDS}, "gross": dict.fromkeys(SPECTRAL_FIELDS)})
            for k, col in SPECTRAL_FIELDS.items():
                x = float(p[cols[col]]) if col in cols else None
                if p[1] == "gross":
                    row["gross"][k] = x
                else:
                    row["axle"][k].append(x)
    if not vehicle or not tables:
        sys.exit(f"accuracy_report: {path}: not a wim-sim spectral table")
    return vehicle, tables, windowed


def cmd_floor(a):
    points, windows = [], set()
    for path in a.spectral:
        vehicle, tables, windowed = parse_spectral(path)
        windows.add(windowed)
        # the relative terms (the floor's one payload, as before) from the highest payload
        top = max(tables, key=lambda k: -1 if k is None else k)
        rows = tables[top]
        fracs = sorted(k for k in tables if k is not None)
        for v in sorted(rows):
            ax, gr = rows[v]["axle"], rows[v]["gross"]
            pt = {"vehicle": vehicle, "speed_kmh": v, "axle_rel": ax["rel"], "gross_rel": gr["rel"]}
            if gr["joint_rel"] is not None and None not in ax["joint_rel"]:
                # the deterministic load of the joint's own profile, signed (wim_spectral_joint)
                pt["axle_joint_rel"] = ax["joint_rel"]
                pt["gross_joint_rel"] = gr["joint_rel"]
            if gr["joint_kn"] is not None and None not in ax["joint_kn"]:
                # the same in kN: nearly independent of the payload, so it is divided by each
                # passage's own static load
                pt["axle_joint_kn"] = ax["joint_kn"]
                pt["gross_joint_kn"] = gr["joint_kn"]
            if len(fracs) >= 2 and all(v in tables[q] for q in fracs):
                # the road's sigma in kN at each payload point: read at each passage's own
                # static load (wim_acc_floor_road_at)
                pt["payloads"] = [{"fraction": q, "axle_static_kn": tables[q][v]["axle"]["static_kn"],
                                   "axle_sigma_kn": tables[q][v]["axle"]["sigma_kn"],
                                   "gross_static_kn": tables[q][v]["gross"]["static_kn"],
                                   "gross_sigma_kn": tables[q][v]["gross"]["sigma_kn"]} for q in fracs]
            points.append(pt)
    road_window = ("of the load averaged over each axle's time on the joint" if windows == {True}
                   else "of the instantaneous load" if windows <= {False, None} else "mixed windows")
    doc = {"schema": "wim-floor/1", "road_class": a.road,
           "source": "wim-sim spectral (seed 000); *_rel at each type's maximum payload, payloads: "
                     "the road's sigma in kN (" + road_window + ") at points of the payload range, read at each passage's "
                     "static load; *_joint_rel, *_joint_kn: the joint's own height profile "
                     "(wim_spectral_joint), at the maximum payload",
           "points": points}
    with open(a.output, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def cmd_unit_factor(a):
    """Load factor 1 (and no heavy-vehicle term) in every lane's calibration of a site file that
    wim-calibrate wrote: the loads then are what the correction stage itself makes of the joint's
    forces, the speed factor stays (it calibrates the speed measurement, not the load).
    Line-based, for wim_site_to_yaml's layout."""
    out, in_cal, cal_indent, skip_indent = [], False, 0, None
    with open(a.site) as fh:
        lines = fh.read().splitlines()
    for line in lines:
        indent = len(line) - len(line.lstrip(" "))
        body = line.strip()
        if skip_indent is not None:
            if body.startswith("- ") and indent > skip_indent:
                continue
            skip_indent = None
        if body == "calibration:":
            in_cal, cal_indent = True, indent
            out.append(line)
            continue
        if in_cal and body and indent <= cal_indent:
            in_cal = False
        if in_cal and indent == cal_indent + 2:
            key = body.split(":", 1)[0]
            if key == "factor":
                out.append(" " * indent + "factor: 1")
                continue
            if key == "points":
                skip_indent = indent
                continue
            if key == "heavy_offset":  # the heavy vehicles' factor and offset: none either
                continue
            if key == "id":
                out.append(line[:-1] + '-factor1"' if line.endswith('"') else line + "-factor1")
                continue
        out.append(line)
    with open(a.output, "w") as fh:
        fh.write("\n".join(out) + "\n")


# ---------------------------------------------------------------- helpers

HEAVY = ("Lkw", "LkwA", "Sattel-Kfz", "Bus")
CLASSES = ["A(5)", "B+(7)", "B(10)", "C(15)", "D+(20)", "D(25)", "E"]
CRITERIA = [("gross", "gross weight"), ("group", "group of axles"), ("single", "single axle"),
            ("axle_of_group", "axle of a group"), ("speed", "speed"), ("spacing", "axle spacing")]


def f(v, prec=2, unit=""):
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{prec}f}{unit}"


def fp(v, prec=1):
    return "–" if v is None else f"{100 * v:.{prec}f} %"


def band_label(b):
    lo, hi = b["lo_kmh"], b["hi_kmh"]
    if hi is None:
        return "all speeds" if not lo else f"> {lo:g}"
    return f"{lo:g}–{hi:g}"


def bands_of(rep):
    """The speed bands with passages in them, then all speeds."""
    return [b for b in rep["bands"] if b["vehicles"]] + [rep["overall"]]


def table(header, rows, align=None):
    align = align or ["l"] + ["r"] * (len(header) - 1)
    out = ["| " + " | ".join(header) + " |",
           "|" + "|".join(":---" if x == "l" else "---:" for x in align) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def cls_idx(name):
    return CLASSES.index(name) if name in CLASSES else None


def cost_cell(c, with_ms=False):
    if c is None or c.get("class") in (None, "n/a"):
        n = c.get("n", 0) if c else 0
        return f"n/a (n = {n})"
    s = f"{c['class']} ({c['delta_min_pct']:.1f})"
    if with_ms:
        s += f", {c['mean_pct']:+.2f} ± {c['sd_pct']:.2f}"
    return s


def read_truth(path):
    with open(path) as fh:
        return [json.loads(x) for x in fh if x.strip()]


def machine():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    osname = platform.system()
    try:
        with open("/etc/os-release") as fh:
            for line in fh:
                if line.startswith("PRETTY_NAME="):
                    osname = line.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    return f"{os.cpu_count()} cores of an {cpu}, {osname}"


def git_rev(root):
    try:
        return subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


# ---------------------------------------------------------------- targets


def inst_target(rep):
    worst = None
    for b in rep["bands"]:
        q = b["q"]["axle_inst"]
        if q["n"] and (worst is None or q["within"] < worst[1]):
            worst = (band_label(b), q["within"])
    # a band without passages (above the scenario's top speed) is left out; one with passages
    # but no weighed axle counts as failed
    empty = [band_label(b) for b in rep["bands"] if b["vehicles"] and not b["q"]["axle_inst"]["n"]]
    txt = f"worst band {worst[0]} km/h: {fp(worst[1])}" if worst else "no data"
    if empty:
        txt += f" (no axle weighed in {', '.join(empty)})"
    return txt, worst is not None and worst[1] >= 0.95 and not empty


def targets(road, rep, rep_f1=None):
    """[(name, value text, met: True/False/None)] for one method on one road; rep_f1: the same
    method with load factor 1, for the target against the instantaneous force."""
    o, c = rep["overall"], rep["counts"]
    out = []
    if rep_f1 is not None:
        txt, met = inst_target(rep_f1)
        out.append(("95 % of axles ≥ 20 kN within ±2 % of the instantaneous force, every band "
                    "(load factor 1)", txt, met))
        # not a target: the calibration maps the loads to the static ones (the heavy-vehicle
        # term adds kN the tyre never put on the joint), so this row is for information
        txt, _ = inst_target(rep)
        out.append(("the same with the calibrated loads (for information: they aim at the static "
                    "load)", txt, None))
    else:
        txt, met = inst_target(rep)
        out.append(("95 % of axles ≥ 20 kN within ±2 % of the instantaneous force, every band", txt, met))

    def cost_target(key, want, label):
        cr, fl, idl = o["cost"][key], o["cost_floor"][key], o["cost_ideal"][key]
        got, fi = cls_idx(cr["class"]), cls_idx(fl["class"])
        wi = cls_idx(want)
        if got is None:
            return (label, f"n/a (n = {cr['n']})", None)
        txt = f"{cr['class']}, δ_min {cr['delta_min_pct']:.1f} %"
        if fi is not None:
            txt += f" (floor {fl['class']}, {fl['delta_min_pct']:.1f} %"
            rd = o.get("cost_floor_road", {}).get(key)
            if rd and cls_idx(rd["class"]) is not None:
                txt += f"; road only {rd['class']}, {rd['delta_min_pct']:.1f} %"
            if cls_idx(idl["class"]) is not None:
                txt += f"; perfect joint {idl['class']}, {idl['delta_min_pct']:.1f} %"
            txt += ")"
        if got <= wi:
            return (label, txt, True)
        if fi is not None and fi > wi:
            # the vehicles' own dynamic load makes the class impossible here: within 10 % of the floor
            ok = cr["delta_min_pct"] <= 1.1 * fl["delta_min_pct"]
            return (label, txt + f"; floor above {want}: needs δ_min ≤ {1.1 * fl['delta_min_pct']:.1f} %", ok)
        return (label, txt, False)

    if road == "A":
        out.append(cost_target("gross", "A(5)", "gross weight A(5) against static (COST 323)"))
        out.append(cost_target("single", "B+(7)", "single axles B+(7) or better"))
    else:
        out.append(cost_target("gross", "B+(7)", "gross weight B+(7) against static (COST 323)"))
    for key, lim, label in (("speed", 0.95, "speed within ±1 % (95 %)"),
                            ("spacing", 0.95, "axle spacing within ±2 % (95 %)"),
                            ("offset", 0.95, "lateral offset within ±5 cm (95 %)")):
        q = o["q"][key]
        out.append((label, f"{fp(q['within'])} (p95 {f(q['p95_abs'], 3 if key == 'offset' else 2)}"
                    f"{' m' if key == 'offset' else ' %'})", q["within"] is not None and q["within"] >= lim))
    det = c["axles_detected"] / c["truth_axles"] if c["truth_axles"] else None
    out.append(("≥ 99.9 % of axles detected", f"{fp(det, 2)} ({c['axles_detected']}/{c['truth_axles']})",
                det is not None and det >= 0.999))
    ok = c["ok"] / rep["truth_vehicles"] if rep["truth_vehicles"] else None
    out.append(("≥ 99.5 % of vehicles assembled correctly", f"{fp(ok, 2)} ({c['ok']}/{rep['truth_vehicles']})",
                ok is not None and ok >= 0.995))
    hv = c["heavy_class_ok"] / c["heavy"] if c["heavy"] else None
    out.append(("TLS 8+1 class right for ≥ 98 % of heavy vehicles",
                f"{fp(hv, 1)} ({c['heavy_class_ok']}/{c['heavy']})", hv is not None and hv >= 0.98))
    return out


def mark(met):
    return "met" if met else ("not met" if met is False else "n/a")


# ---------------------------------------------------------------- SVG

COLOURS = {"area": "#1f77b4", "modal": "#2ca02c", "seed001": "#ff7f0e", "peak": "#d62728"}
FALLBACK = ["#9467bd", "#8c564b", "#17becf", "#7f7f7f"]


def colour(m, i):
    return COLOURS.get(m, FALLBACK[i % len(FALLBACK)])


def read_errors(path, label):
    """Per axle >= 20 kN static, from --csv-errors: (speed, error vs instantaneous, error vs static,
    the instantaneous force vs static, floor sigma/static), errors in %."""
    pts = []
    with open(path) as fh:
        for r in csv.DictReader(fh):
            if r["kind"] != "axle" or r["method"] != label or not r["err_inst_pct"]:
                continue
            st = float(r["static_kn"])
            if st < 20:
                continue
            ideal = 100 * (float(r["inst_kn"]) - st) / st
            fl = 100 * float(r["floor_rel"]) if r["floor_rel"] else float("nan")
            pts.append((float(r["speed_kmh"]), float(r["err_inst_pct"]), float(r["err_static_pct"]), ideal, fl))
    return pts


def binned(pts, k=1, width=10.0, lo=0.0, hi=140.0):
    """Per speed bin of the k-th error: (centre, mean, sd, p95 |e|), bins of at least 5 axles."""
    out = []
    x = lo
    while x < hi:
        e = [p[k] for p in pts if x <= p[0] < x + width and not math.isnan(p[k])]
        if len(e) >= 5:
            mean = sum(e) / len(e)
            sd = math.sqrt(sum((v - mean) ** 2 for v in e) / (len(e) - 1))
            ab = sorted(abs(v) for v in e)
            h = (len(ab) - 1) * 0.95
            i = int(h)
            p95 = ab[i] + (h - i) * (ab[min(i + 1, len(ab) - 1)] - ab[i])
            out.append((x + width / 2, mean, sd, p95, math.sqrt(sum(v * v for v in e) / len(e))))
        x += width
    return out


def svg_plot(work, methods, roads, path, inst_suffix):
    """Three rows of panels per road: against the instantaneous force (all methods, and a zoom
    without the raw-peak baseline), and the calibrated loads against the static load with the
    spectral floor and a perfect joint beside them."""
    W, H = 1000, 1100
    ml, mr, mt, mb, gap = 70, 20, 115, 45, 70
    cols, rows = len(roads), 3
    pw = (W - ml - mr - (cols - 1) * 50) / cols
    ph = (H - mt - mb - (rows - 1) * gap) / rows
    inst = {(r, m): read_errors(os.path.join(work, f"{r}-{m}{inst_suffix}.csv"), m + inst_suffix)
            for r in roads for m in methods}
    stat = {(r, m): read_errors(os.path.join(work, f"{r}-{m}.csv"), m) for r in roads for m in methods}

    def span(data, k):
        lo, hi = -10.0, 10.0
        for v in data.values():
            for _, mn, sd, p95, _ in binned(v, k):
                lo = min(lo, mn - sd, -p95 if mn < 0 else lo)
                hi = max(hi, mn + sd, p95 if mn >= 0 else hi)
        return 10 * math.floor(max(lo, -200) / 10), 10 * math.ceil(min(hi, 200) / 10)

    spans = [span(inst, 1), (-10.0, 10.0), span(stat, 2)]
    s = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" '
         'font-family="sans-serif" font-size="12">',
         f'<rect width="{W}" height="{H}" fill="white"/>',
         f'<text x="{W / 2}" y="22" text-anchor="middle" font-size="15">Axle load errors against speed '
         '(axles ≥ 20 kN)</text>',
         f'<text x="{W / 2}" y="40" text-anchor="middle" fill="#555">per 10 km/h: line mean, shaded mean ± sd, '
         'dashed 95th percentile of |error|; dots: the default method\'s axles</text>',
         f'<text x="{W / 2}" y="56" text-anchor="middle" fill="#555">bottom row, grey: ± the spectral floor\'s σ '
         'of the road alone (dotted) and ± the σ of a perfect joint, the instantaneous force itself (dashed)</text>']
    lx = W / 2 - 60 * len(methods)
    for mi, m in enumerate(methods):
        s.append(f'<rect x="{lx}" y="70" width="16" height="4" fill="{colour(m, mi)}"/>')
        s.append(f'<text x="{lx + 22}" y="76">{m}</text>')
        lx += 120
    titles = ["against the instantaneous tyre force" + (" (load factor 1)" if inst_suffix else ""),
              "the same, zoom ±10 % without the raw peak",
              "calibrated, against the static load"]
    for ci, road in enumerate(roads):
        for ri in range(rows):
            x0 = ml + ci * (pw + 50)
            y0 = mt + ri * (ph + gap)
            ylo, yhi = spans[ri]
            data, k = (inst, 1) if ri < 2 else (stat, 2)
            xs = lambda v: x0 + pw * v / 140.0  # noqa: E731
            ys = lambda e: y0 + ph * (yhi - e) / (yhi - ylo)  # noqa: E731
            clip = f"clip{ci}{ri}"
            s.append(f'<clipPath id="{clip}"><rect x="{x0}" y="{y0}" width="{pw}" height="{ph}"/></clipPath>')
            s.append(f'<text x="{x0 + pw / 2}" y="{y0 - 10}" text-anchor="middle" font-size="12.5">'
                     f'road class {road.upper()}: {titles[ri]}</text>')
            s.append(f'<rect x="{x0}" y="{y0}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>')
            step = 2 if yhi - ylo <= 20 else (10 if yhi - ylo <= 100 else 20)
            e = math.ceil(ylo / step) * step
            while e <= yhi + 1e-9:
                y = ys(e)
                s.append(f'<line x1="{x0}" y1="{y:.1f}" x2="{x0 + pw}" y2="{y:.1f}" '
                         f'stroke="{"#888" if e == 0 else "#e5e5e5"}"/>')
                s.append(f'<text x="{x0 - 6}" y="{y + 4:.1f}" text-anchor="end">{e:g}</text>')
                e += step
            if ri == 1:
                for lim in (-2, 2):
                    s.append(f'<line x1="{x0}" y1="{ys(lim):.1f}" x2="{x0 + pw}" y2="{ys(lim):.1f}" '
                             'stroke="#2a2" stroke-dasharray="6,3"/>')
                s.append(f'<text x="{x0 + pw - 4}" y="{ys(2) - 4:.1f}" text-anchor="end" fill="#2a2">'
                         'target ±2 %</text>')
            for v in range(0, 141, 20):
                s.append(f'<text x="{xs(v):.1f}" y="{y0 + ph + 16}" text-anchor="middle">{v}</text>')
            s.append(f'<text x="{x0 + pw / 2}" y="{y0 + ph + 34}" text-anchor="middle">speed (km/h)</text>')
            s.append(f'<text x="{x0 - 45}" y="{y0 + ph / 2}" text-anchor="middle" '
                     f'transform="rotate(-90 {x0 - 45} {y0 + ph / 2})">error (%)</text>')
            s.append(f'<g clip-path="url(#{clip})">')
            if ri == 2:
                ref = data[(road, methods[0])]
                for kk, dash in ((4, "2,3"), (3, "6,3")):
                    b = binned(ref, kk)
                    for sign in (1, -1):
                        # the floor is a sigma already; a perfect joint's sd around its own mean
                        pts = " ".join(f"{xs(x):.1f},{ys(sign * (rms if kk == 4 else sd)):.1f}"
                                       for x, _, sd, _, rms in b)
                        s.append(f'<polyline fill="none" stroke="#777" stroke-width="1.5" '
                                 f'stroke-dasharray="{dash}" points="{pts}"/>')
            for mi, m in enumerate(methods):
                if ri == 1 and m == methods[-1] and len(methods) > 1:
                    continue  # the raw-peak baseline does not fit the zoom
                col = colour(m, mi)
                pts = data[(road, m)]
                b = binned(pts, k)
                if b:
                    up = " ".join(f"{xs(x):.1f},{ys(mn + sd):.1f}" for x, mn, sd, _, _ in b)
                    dn = " ".join(f"{xs(x):.1f},{ys(mn - sd):.1f}" for x, mn, sd, _, _ in reversed(b))
                    s.append(f'<polygon points="{up} {dn}" fill="{col}" fill-opacity="0.15" stroke="none"/>')
                if ri == 1 and mi == 0:
                    s.append(f'<g fill="{col}" fill-opacity="0.3">')
                    s += [f'<circle cx="{xs(p[0]):.1f}" cy="{ys(p[1]):.1f}" r="1.2"/>' for p in pts
                          if ylo <= p[1] <= yhi]
                    s.append("</g>")
                if b:
                    s.append('<polyline fill="none" stroke="{}" stroke-width="2" points="{}"/>'.format(
                        col, " ".join(f"{xs(x):.1f},{ys(mn):.1f}" for x, mn, _, _, _ in b)))
                    s.append('<polyline fill="none" stroke="{}" stroke-width="1.5" stroke-dasharray="5,3" '
                             'points="{}"/>'.format(col, " ".join(f"{xs(x):.1f},{ys(p):.1f}" for x, _, _, p, _ in b)))
            s.append("</g>")
    s.append("</svg>")
    with open(path, "w") as fh:
        fh.write("\n".join(s) + "\n")


# ---------------------------------------------------------------- document


def scenario_summary(truth):
    heavy = sum(1 for t in truth if t["class_tls"] in HEAVY)
    axles = sum(t["n_axles"] for t in truth)
    heavy_axles = sum(1 for t in truth for a in t["axles"] if a["static_kn"] >= 20)
    strad = sum(1 for t in truth if t["straddling"])
    sp = [t["speed_kmh"] for t in truth]
    types = {}
    for t in truth:
        types[t["vehicle"]] = types.get(t["vehicle"], 0) + 1
    return {"n": len(truth), "heavy": heavy, "axles": axles, "axles20": heavy_axles, "straddling": strad,
            "vmin": min(sp) if sp else 0, "vmax": max(sp) if sp else 0, "types": types}


IDEAL = {"axle_static": "ideal_axle_static", "gross_static": "ideal_gross_static"}
IDEAL_COST = ("gross", "group", "single", "axle_of_group")


def load_table(reps, methods, q, floor, labels=None):
    """Bands x methods; against static also the floor's sd and the sd of a perfect joint."""
    labels = labels or methods
    ideal = IDEAL.get(q) if floor else None
    header = ["band (km/h)", "n"]
    if floor:
        header += ["floor σ (%)", "road only σ (%)", "joint profile: mean ± sd (%)"]
    if ideal:
        header.append("perfect joint: mean ± sd (%)")
    for lb in labels:
        header += [f"{lb}: mean ± sd (%)", "p95 \\|e\\|", "within ±2 %"]
    rows = []
    first = reps[methods[0]]
    for bi, b in enumerate(bands_of(first)):
        st0 = b["q"][q]
        r = [band_label(b), st0["n"]]
        if floor:
            # .get: wim-accuracy JSON from before the joint-profile term has the floor alone
            jm, jsd = st0.get("floor_joint_mean"), st0.get("floor_joint_sd")
            r += [f(st0["floor_sd"]), f(st0.get("floor_road_sd", st0["floor_sd"])),
                  f"{f(jm)} ± {f(jsd)}" if jm is not None else "–"]
        if ideal:
            iq = b["q"][ideal]
            r.append(f"{f(iq['mean'])} ± {f(iq['sd'])}" if iq["n"] else "–")
        for m in methods:
            st = bands_of(reps[m])[bi]["q"][q]
            r += [f"{f(st['mean'])} ± {f(st['sd'])}" if st["n"] else "–", f(st["p95_abs"]), fp(st["within"])]
        rows.append(r)
    return table(header, rows)


def cost_tables(reps, methods):
    header = ["criterion", "band (km/h)", "n", "floor", "floor, road only", "perfect joint"] + methods
    rows = []
    first = reps[methods[0]]
    for key, name in CRITERIA:
        for bi, b in enumerate(bands_of(first)):
            c0 = b["cost"][key]
            load = key in IDEAL_COST
            road = b.get("cost_floor_road", b["cost_floor"])
            r = [name if bi == 0 else "", band_label(b), c0["n"], cost_cell(b["cost_floor"][key]) if load else "–",
                 cost_cell(road[key]) if load else "–", cost_cell(b["cost_ideal"][key]) if load else "–"]
            for m in methods:
                r.append(cost_cell(bands_of(reps[m])[bi]["cost"][key]))
            if b is first["overall"]:
                r = [f"**{x}**" if i >= 1 and x not in ("", "–") else x for i, x in enumerate(r)]
            rows.append(r)
    return table(header, rows)


def counts_table(reps, methods):
    def frac(a, b):
        return f"{a}/{b} ({100 * a / b:.2f} %)" if b else str(a)
    rows = [
        ("passages (truth)", lambda r, c: r["truth_vehicles"]),
        ("records", lambda r, c: r["records"]),
        ("axles detected", lambda r, c: frac(c["axles_detected"], c["truth_axles"])),
        ("ghost axles", lambda r, c: c["ghost_axles"]),
        ("vehicles matched", lambda r, c: frac(c["matched"], r["truth_vehicles"])),
        ("assembled correctly", lambda r, c: frac(c["ok"], r["truth_vehicles"])),
        ("missed vehicles", lambda r, c: c["missed"]),
        ("split (one passage, several records)", lambda r, c: c["split"]),
        ("merged (records holding several passages)", lambda r, c: c["merged_records"]),
        ("passages in merged records", lambda r, c: c["merged_truths"]),
        ("wrong axle count", lambda r, c: c["axle_mismatch"]),
        ("ghost records", lambda r, c: c["ghosts"]),
        ("straddlers assembled correctly", lambda r, c: frac(c["straddling_ok"], c["straddling"])),
        ("valid records", lambda r, c: frac(r["valid_records"], r["records"])),
        ("flagged records (any quality flag)", lambda r, c: frac(r["flagged_records"], r["records"])),
        ("TLS 8+1 class right (matched)", lambda r, c: frac(c["class_ok"], c["matched"])),
        ("TLS 8+1 class right, heavy vehicles", lambda r, c: frac(c["heavy_class_ok"], c["heavy"])),
    ]
    out = []
    for name, fn in rows:
        out.append([name] + [fn(reps[m], reps[m]["counts"]) for m in methods])
    return table(["count"] + methods, out, ["l"] + ["r"] * len(methods))


def kin_table(rep):
    header = ["band (km/h)", "speed n", "speed mean ± sd (%)", "p95 \\|e\\| (%)", "within ±1 %",
              "moments principle mean ± sd (%)", "centroid principle mean ± sd, within ±1 %", "spacing n", "spacing mean ± sd (%)", "within ±2 %", "offset n",
              "offset mean ± sd (m)", "p95 \\|e\\| (m)", "within ±5 cm"]
    rows = []
    for b in bands_of(rep):
        s, p, o = b["q"]["speed"], b["q"]["spacing"], b["q"]["offset"]
        m = b["q"].get("moments_speed") or {"n": 0}
        mom = f"{f(m['mean'])} ± {f(m['sd'])}" if m["n"] else "–"
        c = b["q"].get("centroid_speed") or {"n": 0}
        cen = f"{f(c['mean'])} ± {f(c['sd'])}, {fp(c['within'])}" if c["n"] else "–"
        rows.append([band_label(b), s["n"], f"{f(s['mean'])} ± {f(s['sd'])}", f(s["p95_abs"]), fp(s["within"]),
                     mom, cen, p["n"], f"{f(p['mean'])} ± {f(p['sd'])}", fp(p["within"]), o["n"],
                     f"{f(o['mean'], 3)} ± {f(o['sd'], 3)}", f(o["p95_abs"], 3), fp(o["within"])])
    return table(header, rows)


def confusion_table(rep):
    cls = rep["confusion"]["classes"]
    mat = rep["confusion"]["matrix"]
    used = [i for i in range(len(cls)) if any(mat[i]) or any(row[i] for row in mat)]
    header = ["true \\ reported"] + [cls[i] for i in used] + ["no record"]
    rows = []
    for i in used:
        if not any(mat[i]):
            continue
        rows.append([cls[i]] + [mat[i][k] if mat[i][k] else "·" for k in used] +
                    [mat[i][len(cls)] if mat[i][len(cls)] else "·"])
    return table(header, rows)


def problems_table(work, road, m, rep):
    """What the passages not assembled correctly are, by speed band (wim-accuracy --problems)."""
    try:
        with open(os.path.join(work, f"{road}-{m}.problems.csv")) as fh:
            rows = [x for x in csv.DictReader(fh) if x["what"] == "passage" and x["method"] == m]
    except OSError:
        return ""
    if not rows:
        return ""
    bands = [b for b in rep["bands"] if b["vehicles"]]
    statuses = sorted({x["status"] for x in rows})

    def band_index(v):
        for i, b in enumerate(bands):
            if v >= b["lo_kmh"] and (b["hi_kmh"] is None or v < b["hi_kmh"]):
                return i
        return 0
    count = {}
    types = {}
    for x in rows:
        k = (x["status"], band_index(float(x["speed_kmh"])))
        count[k] = count.get(k, 0) + 1
        types.setdefault(x["status"], {})
        types[x["status"]][x["vehicle"]] = types[x["status"]].get(x["vehicle"], 0) + 1
    out = [[st] + [count.get((st, i), 0) or "·" for i in range(len(bands))] +
           [", ".join(f"{v} {n}" for v, n in sorted(types[st].items(), key=lambda t: -t[1]))] for st in statuses]
    return (f"\nPassages not assembled correctly (`{m}`), by speed band and vehicle type "
            "(`wim-accuracy --problems`):\n\n" +
            table(["status"] + [band_label(b) for b in bands] + ["vehicle types"], out,
                  ["l"] + ["r"] * len(bands) + ["l"]))


def calibration_text(work, m):
    p = os.path.join(work, f"calibrate-{m}.txt")
    try:
        with open(p) as fh:
            # the work directory's path is no result
            lines = [x.rstrip() for x in fh if x.strip() and not x.startswith("wrote ")]
    except OSError:
        return "(no calibration output)"
    return "\n".join(lines[-14:])


def load_reports(work, roads, methods, suffix):
    reps, opts = {}, None
    for r in roads:
        reps[r] = {}
        for m in methods:
            with open(os.path.join(work, f"{r}-{m}{suffix}.json")) as fh:
                d = json.load(fh)
            reps[r][m] = d["results"][0]
            opts = d["options"]
    return reps, opts


def cmd_doc(a):
    work, methods = a.work, a.methods.split()
    calibrated = a.calibrated == "1"
    roads = ["a", "b"]
    truth = {r: scenario_summary(read_truth(os.path.join(work, f"{r}.truth.jsonl"))) for r in roads}
    reps, opts = load_reports(work, roads, methods, "")
    f1 = "-f1" if calibrated else ""
    reps1 = load_reports(work, roads, methods, f1)[0] if calibrated else reps
    with open(os.path.join(work, "runtime")) as fh:
        t0, t1 = (int(x) for x in fh.read().split())
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    date = datetime.datetime.fromtimestamp(t1, datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    default, baseline = methods[0], methods[-1]
    svg_plot(work, methods, roads, a.svg, f1)

    md = []
    w = md.append
    w("# Accuracy benchmark of the correction stage\n\n")
    w("<!-- generated by tools/accuracy-bench; do not edit by hand, run it again -->\n\n")
    w(f"Every figure on this page was produced by one command, `{a.command}`, from seeded scenarios "
      f"of the virtual test rig ([virtual-test-rig.md](virtual-test-rig.md)) on {machine()}, "
      f"on {date} (commit {git_rev(root)}), in **{t1 - t0} s** wall time including the simulation. "
      "Nothing here is edited by hand.\n\n")
    w(f"Methods compared: **`{default}`** (the default), "
      + ", ".join(f"`{m}`" for m in methods[1:-1]) + (", " if len(methods) > 2 else "")
      + f"and **`{baseline}`**, the naive baseline (raw peak of the lane force × one calibration factor, "
      "kept so that the gain stays visible). "
      + ("Each was calibrated the same way (below)." if calibrated else
         "**Uncalibrated**: `wim-calibrate` was not available when this page was generated.") + "\n\n")

    w("## Set-up\n\n")
    rows = []
    for r in roads:
        t = truth[r]
        rows.append([f"class {r.upper()} (`config/scenarios/bench-class-{r}.yaml`)", t["n"], t["heavy"], t["axles"],
                     t["axles20"], f"{t['vmin']:.1f}–{t['vmax']:.1f}", t["straddling"]])
    w(table(["road", "passages", "heavy vehicles", "axles", "axles ≥ 20 kN", "speeds (km/h)", "straddlers"],
            rows))
    w("\nVehicle types (class A; class B is the same plan on a rougher road): " +
      ", ".join(f"{k} {v}" for k, v in sorted(truth["a"]["types"].items(), key=lambda x: -x[1])) + ".\n\n")
    w("- Traffic: two lanes, every type at speeds uniform over 5–130 km/h, lateral offsets with a 0.25 m "
      "standard deviation, 2 % of the vehicles straddling the two lane segments, no braking.\n")
    w("- Station: `config/bench.yaml` (the rig's two lane segments, as in `config/demo.yaml`), with "
      "`processing: method:` set per method, `site_file:` pointing at that method's site file and "
      "`response_file:` at the joint's response.\n")
    w("- Site set-up: `wim-sim hits` → `wim-calibrate joint` (the modes of each lane segment, once); "
      "`wim-sim hits config/scenarios/hammer.yaml` (a hammer campaign, 120 hits per lane, with the "
      "hammer's log) → `wim-calibrate response` (each lane segment's response: the axles from 90 km/h "
      "take the speed of the load centroid deconvolved from the bearings, docs/correction.md; once); per "
      "method `wim-sim reference --loads` (`config/scenarios/reference.yaml`: two reference trucks, each "
      "loaded and at a part load, at 5, 10, 30, 50, 70, 90, 110 and 130 km/h, five passes each, both lanes, "
      "class A road) → `wim-calibrate reference` (load factor over speed, speed factor, heavy-vehicle "
      "term). Nothing in the correction stage sees the ground truth.\n")
    w("- Two runs per method: the calibrated one (what the station reports; every static-load figure) and "
      "the same site with load factor 1 (modes and speed factor kept), which is what the method itself "
      "makes of the joint's forces: the figures against the instantaneous tyre force come from it, since "
      "the calibration maps the joint's reading to static loads, not to the instantaneous force.\n")
    w("- Floor: `wim-sim spectral` (the spectral method of seed 000 on the vehicles' models, linearised "
      "with each degressive damper at the σ of its own velocity, which matches the time domain within a "
      "few per cent, virtual-test-rig.md) per vehicle type, speed and road class, at each passage's own payload, in two parts. (1) The road: the "
      "standard deviation σ_road of the dynamic load caused by the ISO 8608 roughness, averaged over the "
      "axle's time on the joint as a perfect joint sees it (each wheel's force weighted by its load share "
      "on the lamellae, the truth's `mean_kn`; in the spectral method S_FF(f)·|W(f)|², W the Fourier "
      "transform of that weight; the crossing lasts (joint width + patch length)/v, about 0.6 s at "
      "5 km/h, which filters the body bounce), over the static load; gross: the sum of the axles' means, "
      "each taken when its axle crosses. It is computed in kN for the empty, the half and the fully loaded vehicle (`--payload-points "
      "0,0.5,1` of every body's payload range, which the rig draws uniformly per passage) and read at each "
      "passage's own static axle (gross) load, linearly between those points and held at the ends: σ_road "
      "in kN is far from proportional to the static load (truck2's rear axle at 110 km/h, class A: 4.6 kN "
      "empty, 15.6 % of its 29.4 kN, and 6.8 kN loaded, 6.1 % of 112.8 kN), so an empty vehicle's floor is "
      "not the loaded one's ratio. (2) The joint's own height profile (`wim_spectral_joint`, column `joint/st`): the lamella tops "
      "lie `lamella_drop_mm` below the pavement and the tyre bridges the gaps, so every axle meets the same "
      "deterministic dip; its load, averaged while the axle is on the lamellae (weighted as the truth's "
      "`mean_kn`), over the static load is d, signed. The dip's load in kN hardly depends on the payload "
      "(the tyre and the unsprung mass set it), so the floor's kN at maximum payload are divided by each "
      "passage's own static load: a half-empty axle gets twice the d. A calibration per speed removes d's mean over a band "
      "but not its spread over the types and axles in it, so a band's floor is "
      "σ² = mean(σ_road²) + var(d) over the same axles (gross: vehicles, groups: the static-weighted d of "
      "their axles); the overall row pools the bands' variances about their own means, since the "
      "calibration follows the speed. The floor class is the COST 323 class of errors with mean 0 and that σ. The "
      "\"road only\" columns keep the floor as it was defined before the joint-profile term (σ_road "
      "alone, at each passage's payload as above), and \"joint profile\" gives d's mean ± sd over the band.\n")
    w("- Perfect joint: the true instantaneous tyre force on the lamellae (truth `mean_kn`) taken as the "
      "measurement, against the static load, for the same axles: what a joint that removes its own "
      "dynamics perfectly, uncalibrated, would show. It contains the road's dynamics and the joint-profile "
      "load (with its band mean, which the floor leaves to calibration), and what the floor's linear "
      "model leaves out: the patch length following the dynamic force, the gap's seasonal and daily "
      "change.\n\n")
    for m in methods:
        w(f"<details><summary>calibration of <code>{m}</code></summary>\n\n```\n{calibration_text(work, m)}\n```\n"
          "</details>\n\n")

    w("## Targets (issue 3)\n\n")
    hdr = ["target"]
    cols = []
    for r in roads:
        for m in methods:
            hdr.append(f"{r.upper()}: {m}")
            cols.append((r, m))
    tgt_rows = {}
    order = []
    for r, m in cols:
        for name, val, met in targets(r.upper(), reps[r][m], reps1[r][m] if calibrated else None):
            if name not in tgt_rows:
                tgt_rows[name] = {}
                order.append(name)
            info = met is None and "for information" in name
            tgt_rows[name][(r, m)] = val if info else f"{mark(met)}: {val}"
    w(table(hdr, [[n] + [tgt_rows[n].get(c, "–") for c in cols] for n in order],
            ["l"] * (len(cols) + 1)))
    w("\nA COST 323 class that the floor already makes impossible counts as met when δ_min is within "
      "10 % of the floor's δ_min (issue 3). Gross-weight and single-axle targets apply per road as "
      "stated in issue 3 (class A: gross A(5), single axles B+(7); class B: gross B+(7)). Speed, spacing "
      "and offset targets are judged over all speeds.\n\n")

    w("### In words\n\n")
    for r in roads:
        res = targets(r.upper(), reps[r][default], reps1[r][default] if calibrated else None)
        met = [n for n, _, ok in res if ok]
        notmet = [(n, v) for n, v, ok in res if ok is False]
        w(f"- Road class {r.upper()}, `{default}`: {len(met)} of {sum(ok is not None for _, _, ok in res)} targets met"
          + (": " + "; ".join(met) if met else "") + ".")
        if notmet:
            w(" Not met: " + "; ".join(f"{n} ({v})" for n, v in notmet) + ".")
        w("\n")
    w("\n")

    w("### What the figures say\n\n")
    for r in roads:
        d1 = reps1[r][default]["overall"]["q"]
        dc = reps[r][default]["overall"]
        pk = reps1[r][baseline]["overall"]["q"]
        hb = [b for b in reps[r][default]["bands"] if b["vehicles"]][-1]
        w(f"- Road class {r.upper()}: `{default}` reads the instantaneous tyre force with "
          f"{f(d1['axle_inst']['mean'])} ± {f(d1['axle_inst']['sd'])} % per axle "
          f"({fp(d1['axle_inst']['within'])} within ±2 %, p95 {f(d1['axle_inst']['p95_abs'])} %), the raw peak "
          f"with {f(pk['axle_inst']['mean'])} ± {f(pk['axle_inst']['sd'])} % (p95 {f(pk['axle_inst']['p95_abs'])} %). "
          f"Against static loads its calibrated gross weight is {dc['cost']['gross']['class']} "
          f"(δ_min {f(dc['cost']['gross']['delta_min_pct'], 1)} %); a perfect joint would be "
          f"{dc['cost_ideal']['gross']['class']} ({f(dc['cost_ideal']['gross']['delta_min_pct'], 1)} %) and the "
          f"spectral floor {dc['cost_floor']['gross']['class']} ({f(dc['cost_floor']['gross']['delta_min_pct'], 1)} %"
          + (f"; the road alone {dc['cost_floor_road']['gross']['class']}, "
             f"{f(dc['cost_floor_road']['gross']['delta_min_pct'], 1)} %" if "cost_floor_road" in dc else "") + "). "
          f"In the {band_label(hb)} km/h band the instantaneous force on the lamellae scatters by "
          f"{f(hb['q']['ideal_axle_static']['sd'])} % (axles) around the static load against a floor of "
          f"{f(hb['q']['axle_static']['floor_sd'])} % (the road alone "
          f"{f(hb['q']['axle_static'].get('floor_road_sd', hb['q']['axle_static']['floor_sd']))} %)")
        ideal_sd, floor_sd = hb["q"]["ideal_axle_static"]["sd"], hb["q"]["axle_static"]["floor_sd"]
        dmin, dideal = dc["cost"]["gross"]["delta_min_pct"], dc["cost_ideal"]["gross"]["delta_min_pct"]
        # said only while the numbers bear it out
        if ideal_sd and floor_sd and dmin and dideal and ideal_sd > 1.2 * floor_sd and dmin < 1.2 * dideal:
            w(": the tyre–joint interaction of the rig, not the correction stage, sets the static-load "
              "classes at speed")
        w(".\n")
    w("\n")

    for r in roads:
        R = r.upper()
        w(f"## Road class {R}\n\n")
        w(f"### Axle loads against the instantaneous tyre force (axles ≥ {opts['min_load_kn']:g} kN)\n\n")
        w("What the joint itself can know: the mean tyre force while the axle's patches are on the lamellae "
          "(truth `mean_kn`). The ±2 % target is set on this" +
          (", with load factor 1 (see set-up)" if calibrated else "") + ".\n\n")
        w(load_table(reps1[r], methods, "axle_inst", False))
        if calibrated:
            w("\nThe calibrated loads against the same force (the calibration factor moves them towards the "
              "static loads):\n\n")
            w(load_table(reps[r], methods, "axle_inst", False))
        w(f"\n### Axle loads against the static load (axles ≥ {opts['min_load_kn']:g} kN)\n\n")
        w(load_table(reps[r], methods, "axle_static", True))
        w("\n### Gross weight against the static weight (vehicles > 3.5 t)\n\n")
        w(load_table(reps[r], methods, "gross_static", True))
        w("\n### COST 323 classes against static loads\n\n")
        w(f"Class and δ_min (%) per criterion (plan {opts['plan']}, environment {opts['env']}, "
          f"{'initial' if opts['initial_verification'] else 'not initial'} verification); groups from the "
          f"true spacings (axles closer than {opts['group_spacing_m']:g} m); COST 323 domain: gross weight "
          "> 3.5 t, axle loads > 1 t. Speed and spacing tolerances are the unverified rows of "
          "`wim-standards.md`. \"floor\": errors of mean 0 and the floor's σ (road and joint profile, see "
          "set-up); \"floor, road only\": the same with σ_road alone; \"perfect joint\": the "
          "instantaneous force itself, uncalibrated.\n\n")
        w(cost_tables(reps[r], methods))
        w("\n### Detection and assembly\n\n")
        w(counts_table(reps[r], methods))
        w(problems_table(work, r, default, reps[r][default]))
        w(f"\n### Speed, axle spacing and lateral offset (`{default}`)\n\n")
        w("Offset: per axle, the record's `lateral_offset_m` against the centroid of the true "
          "instantaneous wheel forces, for records on the passage's own lane. Moments principle: the "
          "speed that the first moments of the loads the tyres apply to the lamellae give (the "
          "truth's `speed_moments_kmh`, load-weighted over the axles, uncalibrated): the moments "
          "with the joint's dynamics removed exactly. Its mean is the joint's bias, which the speed "
          "factor removes; its sd is what the tyre force's variation over the crossing leaves, "
          "which no removal of the joint's dynamics from the moments can. Centroid principle: the "
          "same loads' centroid passing the gap centres (`speed_centroid_kmh`, likewise), in which "
          "the tyre force cancels: what the load centroid could reach with the joint's dynamics "
          "removed from it (docs/correction.md).\n\n")
        w(kin_table(reps[r][default]))
        if any(reps[r][m]["overall"]["q"]["speed"]["mean"] != reps[r][default]["overall"]["q"]["speed"]["mean"]
               for m in methods):
            w("\nOverall, other methods: " + "; ".join(
                f"`{m}` speed within ±1 % {fp(reps[r][m]['overall']['q']['speed']['within'])}, spacing within "
                f"±2 % {fp(reps[r][m]['overall']['q']['spacing']['within'])}" for m in methods[1:]) + ".\n")
        w(f"\nSpeed bias beside the load bias (`{default}`" + (", load factor 1" if calibrated else "") +
          ", mean errors per band): a load computed as v·∫S dt / b_eff (the area method) inherits a speed "
          "error one to one.\n\n")
        w(table(["band (km/h)", "speed: mean error (%)", "axle load vs instantaneous: mean error (%)",
                 "gross vs instantaneous: mean error (%)"],
                [[band_label(b), f(b["q"]["speed"]["mean"]), f(b["q"]["axle_inst"]["mean"]),
                  f(b["q"]["gross_inst"]["mean"])] for b in bands_of(reps1[r][default])]))
        w(f"\n### TLS 8+1 classes (`{default}`)\n\n")
        w(confusion_table(reps[r][default]))
        w("\n")

    w("## Errors against speed\n\n")
    w("![axle load errors against speed, per method and road: against the instantaneous force and, "
      "calibrated, against the static load](accuracy-speed.svg)\n\n")
    w("## How the figures are computed\n\n")
    w(f"- Matching (`lib/accuracy.c`): a record and a passage match when their lane sets overlap and their "
      f"first-axle times are closest and within {opts['match_window_s']:g} s, one to one; axles match "
      f"one to one by time (within {opts['axle_window_s']:g} s and 0.45 of the gap to the neighbouring "
      "axles). A passage whose axles are spread over several records is *split*; a record holding "
      "axles of several passages is *merged*; a record with no true axle is a *ghost*. Load errors are "
      "taken from matched records with the right number of axles, axle by axle.\n")
    w("- Errors are relative: (measured − reference) / reference. p95 \\|e\\| is the 95th percentile of "
      "the absolute error; \"within\" is the share inside the target's tolerance.\n")
    w("- COST 323: π₀ = 2Φ(u₀/k − t₀.₉₇₅,ₙ₋₁/√n) − 1 and π = 1 − T((δ−m)/s − t/√n) − T((δ+m)/s − t/√n) "
      "(`wim-standards.md`), δ_min the root of π(δ) = π₀; its worked example is the unit test "
      "`tests/unit/test_accuracy.c`.\n")
    w("- Floor of a group: root-sum-square of its axles' σ (the spectral output has no cross-spectra "
      "between axles, so a group's floor is understated where its axles bounce together).\n")
    w("- Throughput of `wim-process` on these captures: one wall-clock run each, start-up, `--health` and "
      "the records included (the throughput benchmark takes CPU time over several runs: "
      "[performance.md](performance.md)): " + "; ".join(
        throughput(work, r, m) for r in roads for m in methods[:1]) + ".\n\n")
    w("## Reproduce\n\n")
    w(f"```\n{a.command}            # about {t1 - t0} s here; --keep --work DIR keeps the JSON, CSV and "
      "text outputs\n```\n\n")
    w("The work directory holds every run's `wim-accuracy` tables (`a-area.txt`, ...), JSON reports, "
      "per-axle errors (`--csv-errors`) and problem lists (`--problems`); `wim-accuracy --help` lists the "
      "evaluation's options.\n")
    with open(a.md, "w") as fh:
        fh.write("".join(md))


def throughput(work, road, m):
    try:
        with open(os.path.join(work, f"{road}-{m}.time")) as fh:
            t0, t1 = (float(x) for x in fh.read().split())
        with open(os.path.join(work, f"{road}.sim.txt")) as fh:
            txt = fh.read()
        sim_s = float(re.search(r"([0-9.]+) s simulated", txt).group(1))
        # 5 kHz, 7 channels per lane, 2 lanes
        samples = sim_s * 5000 * 14
        return f"road {road.upper()} `{m}`: {samples / (t1 - t0) / 1e6:.0f} M channel-samples/s ({t1 - t0:.2f} s)"
    except (OSError, AttributeError, ValueError, ZeroDivisionError):
        return f"road {road.upper()}: not measured"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    fl = sub.add_parser("floor")
    fl.add_argument("--road", required=True)
    fl.add_argument("-o", "--output", required=True)
    fl.add_argument("spectral", nargs="+")
    u = sub.add_parser("unit-factor")
    u.add_argument("site")
    u.add_argument("output")
    d = sub.add_parser("doc")
    d.add_argument("--work", required=True)
    d.add_argument("--methods", required=True)
    d.add_argument("--md", required=True)
    d.add_argument("--svg", required=True)
    d.add_argument("--command", default="tools/accuracy-bench")
    d.add_argument("--calibrated", default="0")
    a = p.parse_args()
    if a.cmd == "floor":
        cmd_floor(a)
    elif a.cmd == "unit-factor":
        cmd_unit_factor(a)
    else:
        cmd_doc(a)


if __name__ == "__main__":
    main()
