#!/usr/bin/env python3
"""wimd_broker_later.py: MQTT's broker is down when wimd starts: wimd is READY anyway, archives
every vehicle and says "broker down" in STATUS; when the broker comes up, every archived record
arrives on MQTT (at least once, identical to the archive). And across a restart: records the
broker never acknowledged before wimd stopped are published by the next wimd on the same
archive."""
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

    # a run that never reaches its broker, then a restart with the broker up
    port2 = h.free_port()
    cfg2 = h.write_config("wimd2.yaml", [{"name": "cap", "kind": "file", "path": cap, "rate": 0}], mqtt_port=port2,
                          archive="archive2.sqlite")
    wimd = h.start_wimd(cfg2, err="wimd2.log")
    h.wait_for(lambda: "end of input" in h.read("wimd2.log"), 60, "the end of the capture (second run)")
    h.wait_for(lambda: int(h.sql("SELECT count(*) FROM vehicles", archive="archive2.sqlite") or 0) >= n, 20,
               "the second archive filled")
    check(h.stop(wimd) == 0, "SIGTERM with the broker still down")
    pending = int(h.sql("SELECT count(*) FROM outbox WHERE published_at IS NULL", archive="archive2.sqlite"))
    check(pending == n, "%d unacknowledged records in the outbox, expected %d" % (pending, n))
    h.mosquitto(port2)
    h.mqtt_subscriber(port2, "mqtt2.jsonl")
    udp = h.free_port(kind=2)  # an input that stays silent: only the outbox has something to say
    cfg3 = h.write_config("wimd3.yaml", [{"name": "daq", "kind": "udp", "address": "127.0.0.1", "port": udp}],
                          mqtt_port=port2, archive="archive2.sqlite")
    wimd = h.start_wimd(cfg3, err="wimd3.log")
    h.wait_for(lambda: len(h.lines_by_id("mqtt2.jsonl", "mqtt")) >= n, 30, "the outbox published after the restart")
    h.wait_for(lambda: int(h.sql("SELECT count(*) FROM outbox WHERE published_at IS NULL",
                                 archive="archive2.sqlite")) == 0, 20, "the outbox acknowledged")
    check(h.stop(wimd) == 0, "SIGTERM after the restart")
    same_records(h.archive_records("archive2.sqlite"), "the second archive", h.lines_by_id("mqtt2.jsonl", "mqtt"),
                 "MQTT after the restart")
    log("%d unacknowledged records published again after a restart" % n)


if __name__ == "__main__":
    main(test)
