#!/usr/bin/env python3
"""wimd_stop.py: SIGTERM in the middle of a replay: wimd says STOPPING, drains the source's
queue into the correction stage (every frame the source delivered is processed), closes the
vehicles still open, commits them and publishes them, and exits 0 with an intact archive whose
records are the ones wim-process finds (the last ones, cut by the stop, may differ), each of
them also on MQTT and DDS."""
import json
import re

from wimd_harness import check, log, main, same_records


def test(h):
    cap = h.capture("traffic.wcap", 60, 41)
    mqtt_port = h.free_port()
    cfg = h.write_config("wimd.yaml", [{"name": "cap", "kind": "file", "path": cap, "rate": 10}],
                         mqtt_port=mqtt_port)
    expected = h.expected(cap, cfg)
    h.mosquitto(mqtt_port)
    h.mqtt_subscriber(mqtt_port, "mqtt.jsonl")
    h.dds_listener("dds.jsonl")
    notify = h.start_notify()
    wimd = h.start_wimd(cfg)
    h.wait_for(lambda: int(h.sql("SELECT count(*) FROM vehicles") or 0) >= 5, 30, "a few vehicles archived")
    rc = h.stop(wimd)
    check(rc == 0, "SIGTERM: exit status %d" % rc)
    check(notify.count("STOPPING", "1") == 1, "STOPPING=1 sent")
    check(h.integrity() == "ok", "archive integrity_check: %s" % h.integrity())
    text = h.read("wimd.log")
    m = re.search(r"processed (\d+) frames", text)
    check(m is not None, "the processing thread reports what it processed")
    status = notify.last("STATUS") or ""
    total = 1 + 2 * 60 * 20  # the metadata frame and 50 ms frames of two lanes
    log("stopped after %s frames of %d; last STATUS=%s" % (m.group(1), total, status))
    check(int(m.group(1)) < total, "stopped before the end of the capture")
    q = re.search(r"source cap: (\d+) frames queued, 0 dropped", text)
    check(q is not None and q.group(1) == m.group(1),
          "every frame the source queued was processed: %s queued, %s processed" % (q and q.group(1), m.group(1)))

    archive = h.archive_records()
    same_records(archive, "the archive", h.lines_by_id("mqtt.jsonl", "mqtt"), "MQTT")
    same_records(archive, "the archive", h.lines_by_id("dds.jsonl", "dds"), "DDS")
    # up to the stop the records are wim-process's; the ones the stop closed may be cut short
    last_t = max(json.loads(j)["t_ns"] for j in archive.values())
    differ = [rid for rid, j in archive.items() if expected.get(rid) != j]
    for rid in differ:
        check(json.loads(archive[rid])["t_ns"] > last_t - 10 * 10**9,
              "record %s differs from wim-process but was not cut by the stop" % rid)
    log("%d records archived and published before the exit, %d of them cut by the stop" %
        (len(archive), len(differ)))


if __name__ == "__main__":
    main(test)
