#!/usr/bin/env python3
"""wimd_latency.py: how long after the data that complete a vehicle its record reaches a DDS
subscriber (docs/performance.md). wim-sim streams traffic over UDP in real time to a wimd with
the archive, DDS and MQTT on; wimd's debug trace names, for every record, the frame during
whose processing the correction stage emitted it, that frame's data time and when the UDP
source received it; wim-listen --rx-time stamps every record it receives. Joined by record id:

  latency   = receipt at the DDS subscriber - receipt of the completing frame by wimd
              (processing thread, archive commit, DDS), the part wimd adds
  window    = end of the completing frame - last axle of the vehicle, both in data time: how
              much data after its last axle the correction stage needs to decide the vehicle
              (the event's quiet tail, the vehicle's closing condition, the other lanes'
              watermark), rounded up to whole frames
  frame age = frame length: the first sample of a frame is that old when the frame is sent

Prints p50/p95/p99/max of each. Not run by meson test.

usage: tests/bench/wimd_latency.py BUILD_DIR [DURATION_S] [--four-lanes] [--frame-samples N]
                                   [--batch-max-s S] [--no-snippets]"""
import argparse
import os
import re
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from wimd_harness import Harness, bench_scenario, check  # noqa: E402


def pct(xs, p):
    xs = sorted(xs)
    if not xs:
        return float("nan")
    # nearest rank
    k = max(0, min(len(xs) - 1, int(-(-p * len(xs) // 100)) - 1))
    return xs[k]


def summary(name, xs_ms):
    return "%-36s p50 %7.2f  p95 %7.2f  p99 %7.2f  max %7.2f ms" % (
        name, pct(xs_ms, 50), pct(xs_ms, 95), pct(xs_ms, 99), max(xs_ms) if xs_ms else float("nan"))


def scenario_copy(h, src, frame_samples):
    """The scenario with another frame length; vehicle_dir made absolute for the copy."""
    text = open(src).read()
    base = os.path.dirname(os.path.abspath(src))
    text = re.sub(r"(?m)^vehicle_dir:\s*(\S+)", lambda m: "vehicle_dir: " + os.path.normpath(
        os.path.join(base, m.group(1))), text)
    text, n = re.subn(r"(?m)^frame_samples:\s*\d+", "frame_samples: %d" % frame_samples, text)
    check(n == 1, "frame_samples in %s" % src)
    out = h.path("scenario-%d.yaml" % frame_samples)
    with open(out, "w") as f:
        f.write(text)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build")
    ap.add_argument("duration", nargs="?", type=float, default=120)
    ap.add_argument("--four-lanes", action="store_true")
    ap.add_argument("--frame-samples", type=int, default=0, help="frame length (default: the scenario's)")
    ap.add_argument("--batch-max-s", type=float, default=0, help="archive.batch_max_s (default: wimd's)")
    ap.add_argument("--no-snippets", action="store_true", help="archive.snippets: false")
    args = ap.parse_args()
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    h = Harness("bench-latency", args.build, root)
    ok = False
    try:
        scen, rate_hz, frame = bench_scenario(root, args.four_lanes)
        frame = args.frame_samples or frame
        if args.frame_samples:
            scen = scenario_copy(h, scen, args.frame_samples)
        port, udp = h.free_port(), h.free_port(2)
        h.mosquitto(port)
        h.mqtt_subscriber(port, "mqtt.jsonl")
        h.dds_listener("dds.jsonl", rx_time=True)
        # the harness writes batch_max_s 0.1; the default of wimd is what a site gets
        archive_extra = ", batch_max_s: %g" % args.batch_max_s if args.batch_max_s else ""
        if args.no_snippets:
            archive_extra += ", snippets: false"
        cfg = h.write_config("wimd.yaml", [{"name": "daq", "kind": "udp", "address": "127.0.0.1", "port": udp}],
                             mqtt_port=port, level="debug", status_s=10,
                             station="bench-4lane.yaml" if args.four_lanes else None)
        text = open(cfg).read()
        text = re.sub(r"(?m)^archive: \{path: (\S+), batch_max_s: 0\.1\}",
                      lambda m: "archive: {path: %s%s}" % (m.group(1), archive_extra), text)
        open(cfg, "w").write(text)
        batch = re.search(r"(?m)^archive: .*", text).group(0)
        h.start_notify()
        w = h.start_wimd(cfg)
        load0 = os.getloadavg()
        rc, _, err = h.run([h.wim_sim, "stream", scen, "--to", "127.0.0.1:%d" % udp, "--rate", "1", "--seed", "7",
                            "--duration", "%g" % args.duration], timeout=args.duration + 120)
        check(rc == 0, "wim-sim stream: %s" % err)
        load1 = os.getloadavg()
        time.sleep(3)
        h.stop(w)
        traces, rx = h.traces("wimd.log"), h.rx_times("dds.jsonl")
        lat, proc, pub, win = [], [], [], []
        flushed = 0
        for rid, t in traces.items():
            if t["frame_rx_ns"] == 0:
                flushed += 1  # closed by the end-of-input flush, no frame to blame
                continue
            if rid not in rx:
                continue
            lat.append((rx[rid] - t["frame_rx_ns"]) * 1e-6)
            proc.append((t["emit_ns"] - t["frame_rx_ns"]) * 1e-6)
            pub.append((rx[rid] - t["emit_ns"]) * 1e-6)
            win.append((t["frame_end_t_ns"] - t["last_axle_t_ns"]) * 1e-6)
        check(lat, "records with a trace and a DDS receipt")
        # what the archive's writer does before publishing grows with the raw snippet it compresses
        sizes = {}
        for line in h.sql("SELECT record_id, sum(n_channels * n_samples * 4) FROM snippets GROUP BY record_id").splitlines():
            rid, b = line.split("|")
            sizes[rid] = int(b)
        pairs = [(sizes.get(rid, 0) / 1e6, (rx[rid] - t["emit_ns"]) * 1e-6) for rid, t in traces.items()
                 if t["frame_rx_ns"] and rid in rx]
        lanes = "4 lanes x 9 channels at 10 kHz" if args.four_lanes else "2 lanes x 7 channels at 5 kHz"
        print("machine: %d CPUs; load average %.2f -> %.2f during the stream" % (os.cpu_count(), load0[0], load1[0]))
        print("%s, %.0f s live over UDP, frames of %d samples (%.1f ms), %s" %
              (lanes, args.duration, frame, 1e3 * frame / rate_hz, batch))
        print("%d records on DDS with a trace (%d more closed by the final flush)" % (len(lat), flushed))
        print(summary("latency (frame in -> DDS)", lat))
        print(summary("  frame in -> record emitted", proc))
        print(summary("  emitted -> DDS (archive, publish)", pub))
        print(summary("window (last axle -> frame end)", win))
        print("frame age: %.1f ms" % (1e3 * frame / rate_hz))
        if any(b for b, _ in pairs):
            n = len(pairs)
            mx, my = sum(b for b, _ in pairs) / n, sum(y for _, y in pairs) / n
            sxx = sum((b - mx) ** 2 for b, _ in pairs)
            slope = sum((b - mx) * (y - my) for b, y in pairs) / sxx if sxx > 0 else float("nan")
            print("raw snippet per record: mean %.2f MB, max %.2f MB; emitted -> DDS ~ %.1f ms + %.1f ms per MB" %
                  (mx, max(b for b, _ in pairs), my - slope * mx, slope))
        ok = True
    finally:
        h.close(ok)


if __name__ == "__main__":
    main()
