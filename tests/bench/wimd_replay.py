#!/usr/bin/env python3
"""wimd_replay.py: end-to-end replay benchmark of wimd (docs/performance.md): a seeded capture of
two-lane traffic (7 channels per lane at 5 kHz) replayed as fast as possible through a file
source into the correction stage, the SQLite archive (with snippets), DDS (a wim-listen
subscriber) and MQTT (a private mosquitto and mosquitto_sub). Prints the replay speed as a
multiple of real time, wimd's CPU time and its peak resident memory. Not run by meson test.

usage: tests/bench/wimd_replay.py BUILD_DIR [DURATION_S] [RUNS]"""
import os
import re
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from wimd_harness import Harness  # noqa: E402


def one_run(h, cap, duration_s, n_expected, k):
    port = h.free_port()
    h.mosquitto(port)
    h.mqtt_subscriber(port, "mqtt%d.jsonl" % k)
    h.dds_listener("dds%d.jsonl" % k)
    cfg = h.write_config("wimd%d.yaml" % k, [{"name": "cap", "kind": "file", "path": cap, "rate": 0}],
                         mqtt_port=port, archive="archive%d.sqlite" % k, level="info", status_s=10)
    h.start_notify() if h.notify is None else None
    n_ready = h.notify.count("READY", "1")
    w = h.start_wimd(cfg, err="wimd%d.log" % k, wait_ready=False)
    h.wait_for(lambda: h.notify.count("READY", "1") > n_ready, 30, "READY")
    t0 = time.monotonic()
    h.wait_for(lambda: "end of input" in h.read("wimd%d.log" % k), 300, "the end of the replay", poll=0.02)
    t1 = time.monotonic()
    h.wait_for(lambda: len(h.lines_by_id("mqtt%d.jsonl" % k, "mqtt")) >= n_expected and
               len(h.lines_by_id("dds%d.jsonl" % k, "dds")) >= n_expected, 120, "every record out", poll=0.02)
    t2 = time.monotonic()
    st = open("/proc/%d/stat" % w.pid).read().split()
    tck = os.sysconf("SC_CLK_TCK")
    hwm = int(re.search(r"VmHWM:\s+(\d+)", open("/proc/%d/status" % w.pid).read()).group(1))
    h.stop(w)
    archived = int(h.sql("SELECT count(*) FROM vehicles", archive="archive%d.sqlite" % k))
    print("run %d: pipeline done after %.2f s (%.0fx real time), all %d records on DDS and MQTT after %.2f s "
          "(%.0fx); archived %d; wimd CPU %.2f s user + %.2f s system; peak RSS %.1f MB" %
          (k, t1 - t0, duration_s / (t1 - t0), n_expected, t2 - t0, duration_s / (t2 - t0), archived,
           int(st[13]) / tck, int(st[14]) / tck, hwm / 1024.0), flush=True)


def main():
    build = sys.argv[1]
    duration_s = float(sys.argv[2]) if len(sys.argv) > 2 else 600
    runs = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    h = Harness("bench", build, root)
    try:
        cap = h.capture("traffic.wcap", int(duration_s), 3)
        cfg = h.write_config("expect.yaml", [{"name": "cap", "kind": "file", "path": cap}])
        n = len(h.expected(cap, cfg))
        print("capture: %.0f s of two-lane traffic, %d vehicles (wim-process)" % (duration_s, n), flush=True)
        for k in range(runs):
            one_run(h, cap, duration_s, n, k)
    finally:
        h.close(True)


if __name__ == "__main__":
    main()
