#!/usr/bin/env python3
"""wimd_live.py: wimd's CPU and memory on a live stream (docs/performance.md). wim-sim streams
traffic over UDP in real time from a process of its own (its CPU is not wimd's) to a wimd with
the archive (snippets included), DDS (a wim-listen subscriber) and MQTT (a private mosquitto
and mosquitto_sub); prints wimd's CPU time as a share of one core, per thread, its resident
memory, the frames it received and dropped and the load average of the machine. Not run by
meson test.

  default:       the rig's two lanes, 7 channels each at 5 kHz (config/scenarios/traffic.yaml)
  --four-lanes:  the real-time target, 4 lanes x 9 channels (8 load cells + gap) at 10 kHz
                 (config/scenarios/bench-4lane.yaml, station config/bench-4lane.yaml)

usage: tests/bench/wimd_live.py BUILD_DIR [DURATION_S] [--four-lanes] [--runs N]"""
import argparse
import collections
import os
import re
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from wimd_harness import Harness  # noqa: E402

TCK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid):
    st = open("/proc/%d/stat" % pid).read().rsplit(")", 1)[1].split()
    return (int(st[11]) + int(st[12])) / TCK  # utime, stime (fields 14, 15)


def thread_cpu(pid):
    """{thread name: CPU seconds} summed over the threads of that name."""
    out = collections.Counter()
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            raw = open("/proc/%d/task/%s/stat" % (pid, tid)).read()
        except FileNotFoundError:
            continue
        name = raw[raw.index("(") + 1:raw.rindex(")")]
        st = raw.rsplit(")", 1)[1].split()
        out[name] += (int(st[11]) + int(st[12])) / TCK
    return out


def one_run(h, args, k):
    port, udp = h.free_port(), h.free_port(2)
    h.mosquitto(port)
    h.mqtt_subscriber(port, "mqtt%d.jsonl" % k)
    h.dds_listener("dds%d.jsonl" % k)
    station = "bench-4lane.yaml" if args.four_lanes else None
    cfg = h.write_config("wimd%d.yaml" % k, [{"name": "daq", "kind": "udp", "address": "127.0.0.1", "port": udp,
                                              "queue_frames": 256}],
                         mqtt_port=port, level="info", status_s=10, station=station,
                         archive="archive%d.sqlite" % k)
    if h.notify is None:
        h.start_notify()
    n_ready = h.notify.count("READY", "1")
    w = h.start_wimd(cfg, err="wimd%d.log" % k, wait_ready=False)
    h.wait_for(lambda: h.notify.count("READY", "1") > n_ready, 30, "READY")
    cmd = [h.wim_sim, "stream"]
    if args.four_lanes:
        cmd.append(os.path.join(h.root, "config", "scenarios", "bench-4lane.yaml"))
    cmd += ["--to", "127.0.0.1:%d" % udp, "--rate", "1", "--seed", str(5 + k), "--duration", "%g" % args.duration]
    sender = h.spawn(cmd, err="sim%d.log" % k)
    # measure while the stream flows: past the start-up, ending before the sender does
    time.sleep(3)
    load0 = os.getloadavg()
    c0, t0, th0, s0 = cpu_s(w.pid), time.monotonic(), thread_cpu(w.pid), cpu_s(sender.pid)
    time.sleep(max(1.0, args.duration - 6))
    c1, t1, th1, s1 = cpu_s(w.pid), time.monotonic(), thread_cpu(w.pid), cpu_s(sender.pid)
    load1 = os.getloadavg()
    status = open("/proc/%d/status" % w.pid).read()
    rss = int(re.search(r"VmRSS:\s+(\d+)", status).group(1))
    hwm = int(re.search(r"VmHWM:\s+(\d+)", status).group(1))
    sender.wait(timeout=120)
    time.sleep(2)
    last_status = h.notify.last("STATUS") or ""
    h.stop(w)
    dt = t1 - t0
    what = ("4 lanes x 9 channels at 10 kHz (360 000 channel-samples/s)" if args.four_lanes else
            "2 lanes x 7 channels at 5 kHz (70 000 channel-samples/s)")
    print("run %d: live UDP, %s, %.0f s measured: wimd CPU %.2f s = %.2f %% of one core; "
          "RSS %.1f MB (peak %.1f MB); %s vehicles archived; wim-sim (not counted) %.1f %% of a core; "
          "load average %.2f -> %.2f" %
          (k, what, dt, c1 - c0, 100 * (c1 - c0) / dt, rss / 1024, hwm / 1024,
           h.sql("SELECT count(*) FROM vehicles", archive="archive%d.sqlite" % k), 100 * (s1 - s0) / dt,
           load0[0], load1[0]), flush=True)
    per = sorted(((n, th1[n] - th0.get(n, 0)) for n in th1), key=lambda x: -x[1])
    print("       per thread (%% of one core): %s" %
          ", ".join("%s %.2f" % (n, 100 * c / dt) for n, c in per if c > 0), flush=True)
    print("       last STATUS: %s" % last_status, flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build")
    ap.add_argument("duration", nargs="?", type=float, default=60)
    ap.add_argument("--four-lanes", action="store_true")
    ap.add_argument("--runs", type=int, default=1)
    args = ap.parse_args()
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    h = Harness("bench-live", args.build, root)
    try:
        print("machine: %d CPUs, %s; load average %.2f %.2f %.2f" %
              ((os.cpu_count(), cpu_model()) + os.getloadavg()), flush=True)
        for k in range(args.runs):
            one_run(h, args, k)
    finally:
        h.close(True)


def cpu_model():
    for line in open("/proc/cpuinfo"):
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "?"


if __name__ == "__main__":
    main()
