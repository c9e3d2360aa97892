#!/usr/bin/env python3
"""wimd_broker_later.py: MQTT's broker is down when wimd starts: wimd is READY anyway, archives
every vehicle and says "broker down" in STATUS; when the broker comes up, every archived record
arrives on MQTT (at least once, identical to the archive)."""
from wimd_harness import check, log, main, same_records


def test(h):
    cap = h.capture("traffic.wcap", 40, 31)
    port = h.free_port()  # nothing listens there yet
    cfg = h.write_config("wimd.yaml", [{"name": "cap", "kind": "file", "path": cap, "rate": 0}], mqtt_port=port)
    notify = h.start_notify()
    wimd = h.start_wimd(cfg)
    log("READY with the broker down")
    h.wait_for(lambda: "end of input" in h.read("wimd.log"), 60, "the end of the capture")

    def archived():
        return int(h.sql("SELECT count(*) FROM vehicles") or 0)

    last = [-1]

    def settled():
        n, last[0] = last[0], archived()
        return n == last[0] and n > 0

    h.wait_for(settled, 20, "every vehicle archived while the broker is down", poll=0.5)
    n = last[0]
    h.wait_for(lambda: "archived %d" % n in (notify.last("STATUS") or "") and
               "mqtt 0 (broker down)" in notify.last("STATUS"), 10, "STATUS saying the broker is down")
    log("%d vehicles archived, STATUS=%s" % (n, notify.last("STATUS")))

    h.mosquitto(port)
    h.mqtt_subscriber(port, "mqtt.jsonl")
    log("broker up")
    h.wait_for(lambda: len(h.lines_by_id("mqtt.jsonl", "mqtt")) >= n, 30, "the archived records on MQTT")
    rc = h.stop(wimd)
    check(rc == 0, "SIGTERM: exit status %d" % rc)
    archive = h.archive_records()
    same_records(archive, "the archive", h.lines_by_id("mqtt.jsonl", "mqtt"), "MQTT")
    log("%d records delivered after the broker came up" % len(archive))


if __name__ == "__main__":
    main(test)
