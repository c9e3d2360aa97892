#!/usr/bin/env python3
"""wimd_fault.py: a load cell that reads NaN for 30 s of a 90 s capture and then recovers. wimd logs
the fault with its bad samples, raises it as the STATUS alarm, logs the channel ok again after
it; the lane's records during the fault are archived and flagged sensor_fault, the records after
it carry no such flag, and the archive is what wim-process makes of the same capture."""
import datetime
import json
import os
import re

from wimd_harness import check, log, main, same_records

FAULT_FROM_S, FAULT_TO_S = 15.0, 45.0
CHANNEL = "L1_B2_R"


def test(h):
    with open(os.path.join(h.root, "config", "scenarios", "traffic.yaml")) as f:
        text = f.read()
    text = text.replace("vehicle_dir: ../vehicles", "vehicle_dir: " + os.path.join(h.root, "config", "vehicles"))
    text, n = re.subn(r"^sensors: \{(.*)\}$",
                      r"sensors: {\1, faults: [{channel: %s, kind: nan, from_s: %g, to_s: %g}]}" %
                      (CHANNEL, FAULT_FROM_S, FAULT_TO_S), text, flags=re.M)
    check(n == 1, "traffic.yaml has one sensors line")
    start = re.search(r"^start_time: (\S+)$", text, flags=re.M).group(1)
    t0_ns = int(datetime.datetime.fromisoformat(start.replace("Z", "+00:00")).timestamp()) * 10**9
    with open(h.path("fault.yaml"), "w") as f:
        f.write(text)
    cap = h.path("fault.wcap")
    rc, _, err = h.run([h.wim_sim, "traffic", h.path("fault.yaml"), "--duration", "90", "--seed", "5", "-o", cap],
                       timeout=300)
    check(rc == 0, "wim-sim traffic: %s" % err)

    cfg = h.write_config("wimd.yaml", [{"name": "cap", "kind": "file", "path": cap, "rate": 10}], status_s=0.5)
    expected = h.expected(cap, cfg)
    notify = h.start_notify()
    wimd = h.start_wimd(cfg)
    h.wait_for(lambda: "channel %s (lane 1): nan" % CHANNEL in h.read("wimd.log"), 30, "the NaN channel logged")
    h.wait_for(lambda: "alarm: channel %s nan" % CHANNEL in (notify.last("STATUS") or ""), 10,
               "the channel as the STATUS alarm")
    log("STATUS=%s" % notify.last("STATUS"))
    h.wait_for(lambda: "channel %s (lane 1): ok again" % CHANNEL in h.read("wimd.log"), 30,
               "the channel ok again after the fault")
    h.wait_for(lambda: "end of input" in h.read("wimd.log"), 30, "the end of the capture")
    h.wait_for(lambda: len(h.archive_records()) >= len(expected), 20, "every record archived")
    rc = h.stop(wimd)
    check(rc == 0, "SIGTERM: exit status %d" % rc)
    archived = h.archive_records()
    same_records(expected, "wim-process", archived, "the archive")

    bad = [l for l in h.read("wimd.log").splitlines() if "(lane 1): nan" in l]
    counts = [int(m.group(1)) for m in (re.search(r"nan, (\d+) bad samples", l) for l in bad) if m]
    check(counts and sum(counts) > 0, "bad samples counted in the log: %s" % bad[:2])
    during = after = 0
    for rid, line in archived.items():
        r = json.loads(line)
        if r["lanes"] != [1]:
            continue
        t_s = (r["t_ns"] - t0_ns) / 1e9
        flagged = "sensor_fault" in r["flags"]
        if FAULT_FROM_S + 0.5 < t_s < FAULT_TO_S - 0.5:
            during += 1
            check(flagged and not r["valid"], "record %s at %.1f s, during the fault, not flagged" % (rid, t_s))
        elif t_s > FAULT_TO_S + 2:
            after += 1
            check(not flagged, "record %s at %.1f s, after the fault, still flagged" % (rid, t_s))
    check(during >= 2 and after >= 2, "lane-1 records during and after the fault: %d, %d" % (during, after))
    log("%d records; lane 1: %d flagged during the fault, %d clean after it; bad samples %d" %
        (len(archived), during, after, sum(counts)))


if __name__ == "__main__":
    main(test)
