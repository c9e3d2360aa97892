#!/usr/bin/env python3
"""wimd_e2e.py MODE (file | udp): wimd end to end on a seeded 60 s capture of two-lane traffic,
from a capture-file source or streamed over UDP by wim-sim: every vehicle arrives through DDS
(wim-listen), MQTT (mosquitto_sub) and in the SQLite archive, byte-identical everywhere and
identical to wim-process on the same capture; systemd hears READY, STATUS, WATCHDOG and
STOPPING; SIGTERM exits 0 with an intact archive. Over UDP, every record's latency trace (the
frame that completed it, when that frame arrived, when the record reached the DDS subscriber)
is there and in causal order."""
import os
import sys

from wimd_harness import check, log, main, same_records

MODE = sys.argv.pop(3) if len(sys.argv) > 3 else "file"
SEED = 11
DURATION_S = 60


def test(h):
    cap = h.capture("traffic.wcap", DURATION_S, SEED)
    mqtt_port = h.free_port()
    if MODE == "file":
        # paced at 10x so that the DDS reader has matched long before the first vehicle
        src = {"name": "cap", "kind": "file", "path": cap, "rate": 10}
    else:
        udp_port = h.free_port(kind=2)
        src = {"name": "daq", "kind": "udp", "address": "127.0.0.1", "port": udp_port,
               "allowed": "[127.0.0.1]", "stall_s": 2}
    cfg = h.write_config("wimd.yaml", [src], mqtt_port=mqtt_port)
    expected = h.expected(cap, cfg)
    check(len(expected) >= 10, "wim-process finds vehicles in 60 s of traffic: %d" % len(expected))
    log("wim-process: %d vehicles" % len(expected))

    h.mosquitto(mqtt_port)
    h.mqtt_subscriber(mqtt_port, "mqtt.jsonl")
    h.dds_listener("dds.jsonl", rx_time=MODE == "udp")
    notify = h.start_notify()
    wimd = h.start_wimd(cfg, watchdog_usec=1000000)
    log("wimd ready")
    if MODE == "udp":
        rc, _, err = h.run([h.wim_sim, "stream", "--to", "127.0.0.1:%d" % udp_port, "--rate", "10", "--seed",
                            str(SEED), "--duration", str(DURATION_S)], timeout=120)
        check(rc == 0, "wim-sim stream: %s" % err)
        log("stream sent")

    # the input ends (file finished, or the UDP sender silent for stall_s): the last vehicles
    h.wait_for(lambda: "end of input" in h.read("wimd.log"), 60, "the end of the input")
    h.wait_for(lambda: len(h.lines_by_id("mqtt.jsonl", "mqtt")) >= len(expected) and
               len(h.lines_by_id("dds.jsonl", "dds")) >= len(expected), 30, "every record on MQTT and DDS")

    check(notify.count("WATCHDOG", "1") >= 2, "the watchdog was fed: %d" % notify.count("WATCHDOG", "1"))
    # STATUS= comes every status interval (1 s here)
    want = "vehicles %d, archived %d, dds %d, mqtt %d" % ((len(expected),) * 4)
    h.wait_for(lambda: want in (notify.last("STATUS") or ""), 5, "STATUS with %s (last: %r)" % (want, notify.last("STATUS")))
    log("STATUS=%s" % notify.last("STATUS"))
    rc = h.stop(wimd)
    check(rc == 0, "SIGTERM: exit status %d" % rc)
    check(notify.count("STOPPING", "1") == 1, "STOPPING=1 sent")
    check(h.integrity() == "ok", "archive integrity_check: %s" % h.integrity())

    archive = h.archive_records()
    mqtt = h.lines_by_id("mqtt.jsonl", "mqtt")
    dds = h.lines_by_id("dds.jsonl", "dds")
    same_records(expected, "wim-process", archive, "the archive")
    same_records(archive, "the archive", mqtt, "MQTT")
    same_records(archive, "the archive", dds, "DDS")
    log("%d vehicles identical in wim-process, the archive, MQTT and DDS" % len(archive))
    if MODE == "udp":
        traces, rx = h.traces("wimd.log"), h.rx_times("dds.jsonl")
        check(set(traces) == set(archive), "a latency trace for every record: %d traces, %d records" %
              (len(traces), len(archive)))
        by_frame = [t for t in traces.values() if t["frame_rx_ns"] > 0]
        # the stream ends with silence: only the last vehicles wait for the flush
        check(len(by_frame) >= len(traces) - 4, "records completed by a frame: %d of %d" % (len(by_frame), len(traces)))
        for rid, t in traces.items():
            if t["frame_rx_ns"] == 0:
                continue
            check(t["frame_end_t_ns"] > t["last_axle_t_ns"], "%s: completed by data after its last axle" % rid)
            check(t["frame_rx_ns"] <= t["emit_ns"] <= rx[rid], "%s: received, emitted, then on DDS: %s, rx %d" %
                  (rid, t, rx[rid]))
        log("latency traces: %d records completed by a frame, in causal order" % len(by_frame))


if __name__ == "__main__":
    main(test)
