#!/usr/bin/env python3
"""wimd_live.py: wimd's CPU and memory on a live stream (docs/performance.md): wim-sim streams
two-lane traffic (7 channels per lane at 5 kHz) over UDP in real time to a wimd with the
archive, DDS (a wim-listen subscriber) and MQTT (a private mosquitto); prints wimd's CPU time
as a share of one core and its resident memory. Not run by meson test.

usage: tests/bench/wimd_live.py BUILD_DIR [DURATION_S]"""
import os
import re
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from wimd_harness import Harness  # noqa: E402


def main():
    build = sys.argv[1]
    duration = float(sys.argv[2]) if len(sys.argv) > 2 else 60
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    h = Harness("bench-live", build, root)
    try:
        port, udp = h.free_port(), h.free_port(2)
        h.mosquitto(port)
        h.mqtt_subscriber(port, "mqtt.jsonl")
        h.dds_listener("dds.jsonl")
        cfg = h.write_config("wimd.yaml", [{"name": "daq", "kind": "udp", "address": "127.0.0.1", "port": udp}],
                             mqtt_port=port, level="info", status_s=10)
        h.start_notify()
        w = h.start_wimd(cfg)
        tck = os.sysconf("SC_CLK_TCK")

        def cpu_s():
            st = open("/proc/%d/stat" % w.pid).read().split()
            return (int(st[13]) + int(st[14])) / tck

        sender = h.spawn([h.wim_sim, "stream", "--to", "127.0.0.1:%d" % udp, "--rate", "1", "--seed", "5",
                          "--duration", "%g" % duration])
        time.sleep(2)  # past the start-up
        c0, t0 = cpu_s(), time.monotonic()
        sender.wait(timeout=duration + 60)
        c1, t1 = cpu_s(), time.monotonic()
        status = open("/proc/%d/status" % w.pid).read()
        rss = int(re.search(r"VmRSS:\s+(\d+)", status).group(1))
        hwm = int(re.search(r"VmHWM:\s+(\d+)", status).group(1))
        h.stop(w)
        print("live UDP, 2 lanes x 7 channels at 5 kHz for %.0f s: wimd CPU %.2f s = %.2f %% of one core; "
              "RSS %.1f MB (peak %.1f MB); %s vehicles archived" %
              (t1 - t0, c1 - c0, 100 * (c1 - c0) / (t1 - t0), rss / 1024, hwm / 1024,
               h.sql("SELECT count(*) FROM vehicles")), flush=True)
    finally:
        h.close(True)


if __name__ == "__main__":
    main()
