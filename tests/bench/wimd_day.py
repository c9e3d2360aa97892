#!/usr/bin/env python3
"""wimd_day.py: wimd's resident memory over a simulated day (docs/performance.md). wimd runs a
day of traffic as fast as it can, with the archive (snippets included), DDS (a wim-listen
subscriber) and MQTT (a private mosquitto and mosquitto_sub) on; its RSS is sampled at every
simulated hour (counted in frames from STATUS=) and printed as a series with its slope. The
archive grows on disk; the resident memory must not.

  default: a seeded 600 s capture replayed in a loop (a file source, rate 0, loop: later
           passes are shifted in time, so every vehicle is a new record); the simulator is
           not in wimd's memory
  --sim:   the built-in virtual test rig at full speed (sim source, rate 0, loop: a new
           600 s plan with the next seed every round), traffic never repeats

  --four-lanes: config/scenarios/bench-4lane.yaml and config/bench-4lane.yaml instead of the
           rig's two lanes

usage: tests/bench/wimd_day.py BUILD_DIR [HOURS] [--sim] [--four-lanes] [--max-size-mb N]"""
import argparse
import os
import re
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from wimd_harness import Harness, bench_scenario, check  # noqa: E402


def mem_kb(pid):
    st = open("/proc/%d/status" % pid).read()
    return {k: int(re.search(r"%s:\s+(\d+)" % k, st).group(1)) for k in
            ("VmRSS", "VmHWM", "RssAnon", "RssFile", "RssShmem")}


def big_mappings(pid, min_kb=1024):
    """[(rss_kb, size_kb, name)] of the mappings with at least min_kb resident, largest first."""
    out, cur = [], None
    for line in open("/proc/%d/smaps" % pid):
        f = line.split()
        if re.match(r"^[0-9a-f]+-[0-9a-f]+ ", line):
            lo, hi = (int(x, 16) for x in f[0].split("-"))
            cur = [0, (hi - lo) // 1024, f[5] if len(f) > 5 else "[anon]"]
            out.append(cur)
        elif f[0] == "Rss:" and cur is not None:
            cur[0] = int(f[1])
    return sorted((tuple(m) for m in out if m[0] >= min_kb), reverse=True)


def fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build")
    ap.add_argument("hours", nargs="?", type=float, default=24)
    ap.add_argument("--sim", action="store_true")
    ap.add_argument("--four-lanes", action="store_true")
    ap.add_argument("--max-size-mb", type=float, default=0, help="archive.max_size_mb (default: no limit)")
    args = ap.parse_args()
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    h = Harness("bench-day", args.build, root)
    ok = False
    try:
        scen, rate_hz, frame = bench_scenario(root, args.four_lanes)
        n_lanes = 4 if args.four_lanes else 2
        frames_per_h = n_lanes * 3600 * rate_hz // frame
        if args.sim:
            src = {"name": "rig", "kind": "sim", "scenario": scen, "rate": 0, "loop": "true", "seed": 21}
        else:
            cap = h.path("day.wcap")
            rc, _, err = h.run([h.wim_sim, "traffic", scen, "--duration", "600", "--seed", "21", "-o", cap],
                               timeout=600)
            check(rc == 0, "wim-sim traffic: " + err)
            src = {"name": "cap", "kind": "file", "path": cap, "rate": 0, "loop": "true"}
        port = h.free_port()
        h.mosquitto(port)
        h.mqtt_subscriber(port, "mqtt.jsonl")
        h.dds_listener("dds.jsonl")
        extra = ", max_size_mb: %g" % args.max_size_mb if args.max_size_mb else ""
        cfg = h.write_config("wimd.yaml", [src], mqtt_port=port, level="info", status_s=1,
                             station="bench-4lane.yaml" if args.four_lanes else None, archive_extra=extra)
        h.start_notify()
        w = h.start_wimd(cfg)
        print("machine: %d CPUs; load average %.2f %.2f %.2f at the start" % ((os.cpu_count(),) + os.getloadavg()))
        print("%s, %d lanes at %d Hz, frames of %d samples; %s; archive %s" %
              ("simulator (sim source, rate 0, loop)" if args.sim else "600 s capture replayed in a loop (rate 0)",
               n_lanes, rate_hz, frame, "%d frames per simulated hour" % frames_per_h,
               "max_size_mb %g" % args.max_size_mb if args.max_size_mb else "without retention"))
        print("%5s %8s %9s %8s %8s %8s %10s %9s" % ("hour", "wall_s", "RSS_MB", "anon", "file", "shmem", "archive_MB",
                                                   "vehicles"), flush=True)
        t0 = time.monotonic()
        hours, rss = [], []
        nxt = 0
        db = h.path("archive.sqlite")
        while nxt <= args.hours:
            st = h.notify.last("STATUS") or ""
            m = re.search(r"frames (\d+)", st)
            frames = int(m.group(1)) if m else 0
            if frames >= nxt * frames_per_h:
                mk = mem_kb(w.pid)
                size = sum(os.path.getsize(db + s) for s in ("", "-wal", "-shm") if os.path.exists(db + s))
                va = re.search(r"archived (\d+)", st)
                print("%5d %8.0f %9.1f %8.1f %8.1f %8.1f %10.0f %9s" %
                      (nxt, time.monotonic() - t0, mk["VmRSS"] / 1024, mk["RssAnon"] / 1024, mk["RssFile"] / 1024,
                       mk["RssShmem"] / 1024, size / 1e6, va.group(1) if va else "?"), flush=True)
                hours.append(nxt)
                rss.append(mk["VmRSS"] / 1024)
                nxt += 1
            check(w.poll() is None, "wimd exited: " + h.read("wimd.log")[-2000:])
            time.sleep(0.25)
        wall = time.monotonic() - t0
        hwm = mem_kb(w.pid)["VmHWM"] / 1024
        maps = big_mappings(w.pid)
        last_status = h.notify.last("STATUS")
        h.stop(w, timeout=120)
        later = [(x, y) for x, y in zip(hours, rss) if x >= 1]
        half = [(x, y) for x, y in zip(hours, rss) if x >= hours[-1] / 2]
        print("%.0f simulated hours in %.0f s (%.0fx real time); RSS min %.1f, max %.1f MB (peak VmHWM %.1f MB); "
              "slope over hours 1..%d: %+.3f MB, over hours %d..%d: %+.3f MB per simulated hour" %
              (args.hours, wall, 3600 * args.hours / wall, min(rss), max(rss), hwm, hours[-1],
               fit([x for x, _ in later], [y for _, y in later]), half[0][0], hours[-1],
               fit([x for x, _ in half], [y for _, y in half])))
        print("last STATUS: %s" % last_status)
        print("mappings with 1 MB or more resident at the end (RSS / size MB): %s" %
              ", ".join("%s %.1f/%.1f" % (n, r / 1024, sz / 1024) for r, sz, n in maps))
        print("load average at the end: %.2f %.2f %.2f" % os.getloadavg())
        ok = True
    finally:
        h.close(ok)


if __name__ == "__main__":
    main()
