#!/usr/bin/env python3
"""wimd_stall.py: a UDP source whose DAQ goes silent is detected as stalled after stall_s and
restarted (counted, logged, archived as a source event); the vehicles of the first stream are
closed at the end of its input, and when the DAQ comes back its vehicles arrive too."""
import re

from wimd_harness import check, log, main, same_records


def test(h):
    port = h.free_port(kind=2)
    cfg = h.write_config("wimd.yaml", [{"name": "daq", "kind": "udp", "address": "127.0.0.1", "port": port,
                                        "stall_s": 1.5}])
    caps = [h.capture("a.wcap", 30, 21), h.capture("b.wcap", 30, 22)]
    notify = h.start_notify()
    wimd = h.start_wimd(cfg)

    def stream(seed):
        rc, _, err = h.run([h.wim_sim, "stream", "--to", "127.0.0.1:%d" % port, "--rate", "10", "--seed",
                            str(seed), "--duration", "30"], timeout=120)
        check(rc == 0, "wim-sim stream: %s" % err)

    stream(21)
    h.wait_for(lambda: "source daq: stalled" in h.read("wimd.log"), 20, "the stall detected")
    h.wait_for(lambda: "end of input" in h.read("wimd.log"), 20, "the pipeline flushed at the end of input")
    h.wait_for(lambda: (notify.last("STATUS") or "").startswith("degraded") and
               "alarm: source daq: stalled" in notify.last("STATUS"), 10, "the stall as an alarm in STATUS")
    log("stall detected and restarted; STATUS=%s" % notify.last("STATUS"))
    h.wait_for(lambda: int(h.sql("SELECT count(*) FROM source_events WHERE source = 'daq'")) >= 1, 10,
               "the stall as a source event in the archive")
    stream(22)
    h.wait_for(lambda: re.search(r"source daq: frames again after \d+ restarts", h.read("wimd.log")), 20,
               "frames again after the restart")
    h.wait_for(lambda: h.read("wimd.log").count("end of input") >= 2, 20, "the second stream's end")
    expected = {}
    for c in caps:
        expected.update(h.expected(c, cfg))
    h.wait_for(lambda: len(h.archive_records()) >= len(expected), 20, "both streams' vehicles archived")
    rc = h.stop(wimd)
    check(rc == 0, "SIGTERM: exit status %d" % rc)
    same_records(expected, "wim-process", h.archive_records(), "the archive")
    log("%d vehicles from before and after the stall" % len(expected))


if __name__ == "__main__":
    main(test)
