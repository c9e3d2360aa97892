#!/usr/bin/env python3
"""speed_errors.py: where the speed errors of a capture's records lie (docs/correction.md, "tried
and not kept"): vehicle speeds against the rig's truth per vehicle type, and the axles' own speeds
(axles of 20 kN or more) per position in their group (single, a group's first, middle and last;
a group is axles closer than GROUP_M) and per 20 km/h band, beside the two principles' speeds
from the loads the tyres put on the lamellae, the joint's dynamics left out: the moments
(`speed_moments_kmh`) and the load centroid's passages (`speed_centroid_kmh`, 0 in older truth
files). A record matches a passage of its lane whose first axle is within 50 ms and
which has as many axles. Reads any number of TRUTH RECORDS pairs, e.g. the benchmark's work
directory (`tools/accuracy-bench --keep --work DIR`: DIR/b.truth.jsonl DIR/b-area.jsonl).

usage: tests/bench/speed_errors.py [--min-kmh V] [--max-kmh V] TRUTH RECORDS [TRUTH RECORDS ...]"""
import argparse
import bisect
import collections
import json
import math

GROUP_M = 2.5
MATCH_NS = 50_000_000


def load(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def matches(truth, records):
    """(passage, record) pairs: the record of the passage's lane nearest to its first axle within
    MATCH_NS, with the same number of axles"""
    by_lane = collections.defaultdict(list)
    for r in records:
        by_lane[r["lane"]].append(r)
    for rs in by_lane.values():
        rs.sort(key=lambda r: r["t_ns"])
    keys = {lane: [r["t_ns"] for r in rs] for lane, rs in by_lane.items()}
    for t in truth:
        rs, ks = by_lane.get(t["lane"], []), keys.get(t["lane"], [])
        i = bisect.bisect_left(ks, t["t_ns"])
        near = [r for r in rs[max(i - 1, 0):i + 1] if abs(r["t_ns"] - t["t_ns"]) < MATCH_NS]
        if not near:
            continue
        r = min(near, key=lambda r: abs(r["t_ns"] - t["t_ns"]))
        if r["n_axles"] == t["n_axles"]:
            yield t, r


def position(axles, i):
    prev = axles[i]["spacing_m"] if i > 0 else math.inf
    nxt = axles[i + 1]["spacing_m"] if i + 1 < len(axles) else math.inf
    if nxt < GROUP_M:
        return "first" if prev >= GROUP_M else "middle"
    return "last" if prev < GROUP_M else "single"


def stats(xs):
    n = len(xs)
    m = sum(xs) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / n)
    return n, m, sd, 100.0 * sum(abs(x) < 1.0 for x in xs) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--min-kmh", type=float, default=0.0)
    ap.add_argument("--max-kmh", type=float, default=1e9)
    ap.add_argument("files", nargs="+", help="TRUTH RECORDS pairs")
    a = ap.parse_args()
    if len(a.files) % 2:
        ap.error("TRUTH and RECORDS come in pairs")
    veh = collections.defaultdict(list)
    ax = collections.defaultdict(list)
    prin = collections.defaultdict(list)  # the principles' vehicle speed: the mean of its axles'
    n_pass = n_match = 0
    for tf, rf in zip(a.files[0::2], a.files[1::2]):
        truth = load(tf)
        n_pass += sum(a.min_kmh <= t["speed_kmh"] < a.max_kmh for t in truth)
        for t, r in matches(truth, load(rf)):
            v = t["speed_kmh"]
            if not a.min_kmh <= v < a.max_kmh:
                continue
            n_match += 1
            e = 100.0 * (r["speed_kmh"] / v - 1)
            veh[t["vehicle"]].append(e)
            veh["all"].append(e)
            for what, key in (("moments", "speed_moments_kmh"), ("centroid", "speed_centroid_kmh")):
                s = [x[key] for x in t["axles"] if x.get(key, 0) > 0]
                if s:
                    prin[what].append(100.0 * (sum(s) / len(s) / v - 1))
            band = "%3d-%3d" % (v // 20 * 20, v // 20 * 20 + 20)
            for i, (ta, ra) in enumerate(zip(t["axles"], r["axles"])):
                if ta["static_kn"] < 20:
                    continue
                pos = position(t["axles"], i)
                ax[(band, pos, "measured")].append(100.0 * (ra["speed_kmh"] / v - 1))
                ax[(band, pos, "moments")].append(100.0 * (ta["speed_moments_kmh"] / v - 1))
                if ta.get("speed_centroid_kmh", 0) > 0:
                    ax[(band, pos, "centroid")].append(100.0 * (ta["speed_centroid_kmh"] / v - 1))
    print("passages at %g-%g km/h: %d, matched with as many axles: %d" % (a.min_kmh, min(a.max_kmh, 999), n_pass,
                                                                         n_match))
    if not n_match:
        return
    print("\nvehicle speed error by type (%):")
    print("  %-20s %5s %7s %6s %9s" % ("type", "n", "mean", "sd", "within 1"))
    for k in sorted(veh, key=lambda k: (k == "all", k)):
        print("  %-20s %5d %+7.2f %6.2f %8.1f%%" % ((k,) + stats(veh[k])))
    for what in ("moments", "centroid"):
        if prin[what]:
            print("  %-20s %5d %+7.2f %6.2f %8.1f%%" % (("principle: " + what,) + stats(prin[what])))
    print("\naxle speed error (axles >= 20 kN) by band and position in the group (%):")
    print("  %-8s %-7s %5s  %-15s %-15s %s" % ("km/h", "axle", "n", "measured", "moments", "centroid"))
    print("  %-8s %-7s %5s  %-15s %-15s %s" % ("", "", "", "mean / sd", "mean / sd", "mean / sd"))
    order = {"single": 0, "first": 1, "middle": 2, "last": 3}
    for band, pos in sorted({(b, p) for b, p, _ in ax}, key=lambda k: (k[0], order[k[1]])):
        cols = []
        for what in ("measured", "moments", "centroid"):
            xs = ax.get((band, pos, what))
            cols.append("%+6.2f / %-6.2f" % stats(xs)[1:3] if xs else "%-15s" % "-")
        print("  %-8s %-7s %5d  %s %s %s" % ((band, pos, len(ax[(band, pos, "measured")])) + tuple(cols)))


if __name__ == "__main__":
    main()
