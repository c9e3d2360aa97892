#!/usr/bin/env python3
"""wim_process_stats.py: throughput and memory of the offline correction stage
(docs/performance.md): seeded captures of the rig's two-lane traffic (7 channels per lane at
5 kHz) of 600 s and 3600 s, each run through `wim-process --stats` a few times; prints the
channel-samples per CPU second (reading, CRC checks and the whole correction stage, one
thread) and the peak RSS, which must not grow with the length of the capture. The station is
config/bench.yaml with the benchmark's site file (tests/regression/site-area.yaml: the joint's
modes and the calibration), as at a set-up site: without modes the ringing fits and the load
centroid are skipped. With --response FILE the station also has the joint's response
(wim-calibrate response on a hammer campaign): the axles from 90 km/h on are deconvolved. Not
run by meson test.

usage: tests/bench/wim_process_stats.py BUILD_DIR [RUNS] [--four-lanes] [--site FILE|none]
       [--response FILE]"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import shutil


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build")
    ap.add_argument("runs", nargs="?", type=int, default=3)
    ap.add_argument("--four-lanes", action="store_true", help="config/scenarios/bench-4lane.yaml instead")
    ap.add_argument("--site", help="site file (default: tests/regression/site-area.yaml for two lanes, "
                    "none for four); none: the station without one")
    ap.add_argument("--response", help="response file (wim-calibrate response) for the station")
    args = ap.parse_args()
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    sim = os.path.join(args.build, "tools", "wim-sim")
    proc = os.path.join(args.build, "tools", "wim-process")
    scen = os.path.join(root, "config", "scenarios", "bench-4lane.yaml" if args.four_lanes else "traffic.yaml")
    cfg = os.path.join(root, "config", "bench-4lane.yaml" if args.four_lanes else "bench.yaml")
    tmp = tempfile.mkdtemp(prefix="wim-process-stats-")
    site = args.site or ("none" if args.four_lanes else os.path.join(root, "tests", "regression", "site-area.yaml"))
    try:
        if site != "none" or args.response:
            station = os.path.join(tmp, "station.yaml")
            with open(cfg) as f, open(station, "w") as o:
                o.write(f.read() + "\n")
                if site != "none":
                    o.write("site_file: %s\n" % os.path.abspath(site))
                if args.response:
                    o.write("response_file: %s\n" % os.path.abspath(args.response))
            cfg = station
        print("station: %s%s" % (os.path.basename(args.build and (cfg if site == "none" else "bench.yaml")),
                                   ("" if site == "none" else " + site file " + os.path.relpath(site, root)) +
                                   (" + response file " + args.response if args.response else "")), flush=True)
        print("machine: %d CPUs; load average %.2f %.2f %.2f" % ((os.cpu_count(),) + os.getloadavg()), flush=True)
        for dur in (600, 3600):
            cap = os.path.join(tmp, "traffic-%d.wcap" % dur)
            subprocess.run([sim, "traffic", scen, "--duration", str(dur), "--seed", "3", "-o", cap], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            print("capture: %d s, %.0f MB (%s)" % (dur, os.path.getsize(cap) / 1e6, os.path.basename(scen)),
                  flush=True)
            for k in range(args.runs):
                r = subprocess.run([proc, cap, "--config", cfg, "--stats", "--quiet", "-o", os.devnull],
                                   capture_output=True, text=True, check=True)
                line = [l for l in r.stderr.splitlines() if "channel-samples per CPU second" in l][0]
                print("  run %d: %s (load average %.2f)" % (k, line.replace("wim-process: ", ""), os.getloadavg()[0]),
                      flush=True)
            os.unlink(cap)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
