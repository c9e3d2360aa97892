#!/usr/bin/env python3
"""wimd_reload.py: SIGHUP. With a broken file wimd says RELOADING, logs file:line:column, keeps
the running configuration (vehicles keep coming) and is READY again; with a good file it
reloads (new sources, new log level), records it in the archive's configuration history and
carries on; SIGTERM then exits 0."""
import re
import signal
import os

from wimd_harness import check, log, main


def vehicles(h):
    try:
        return int(h.sql("SELECT count(*) FROM vehicles") or 0)
    except Exception:
        return 0


def test(h):
    scen = h.root + "/config/scenarios/traffic.yaml"
    # live simulated traffic at four times real time: a vehicle every half second or so
    cfg = h.write_config("wimd.yaml", [{"name": "rig", "kind": "sim", "scenario": scen, "rate": 4, "seed": 5,
                                        "loop": "true"}])
    with open(cfg) as f:
        good_text = f.read()
    notify = h.start_notify()
    wimd = h.start_wimd(cfg)
    h.wait_for(lambda: vehicles(h) >= 2, 60, "the first vehicles in the archive")
    n0 = vehicles(h)
    log("running: %d vehicles" % n0)

    # a broken file: an unknown section at a known line
    bad = good_text.rstrip("\n") + "\nno_such_section: {a: 1}\n"
    bad_line = bad.rstrip("\n").count("\n") + 1
    with open(cfg, "w") as f:
        f.write(bad)
    os.kill(wimd.pid, signal.SIGHUP)
    check(notify.wait("RELOADING", "1", n=1, timeout=10), "RELOADING=1 after SIGHUP")
    check(notify.wait("READY", "1", n=2, timeout=10), "READY=1 again after the failed reload")
    h.wait_for(lambda: "keeping the running configuration" in h.read("wimd.log"), 10, "the reload failure logged")
    check(re.search(re.escape(cfg) + r":%d:1: " % bad_line, h.read("wimd.log")),
          "file:line:column of the error in the log")
    check(wimd.poll() is None, "wimd still runs after a broken reload")
    h.wait_for(lambda: vehicles(h) >= n0 + 2, 60, "vehicles after the failed reload")
    n1 = vehicles(h)
    log("broken reload kept the configuration: %d vehicles" % n1)

    # a good file with other sources (another seed) and another log level
    new_text = good_text.replace("seed: 5", "seed: 6").replace("level: debug", "level: info")
    check(new_text != good_text, "the new configuration differs")
    with open(cfg, "w") as f:
        f.write(new_text)
    os.kill(wimd.pid, signal.SIGHUP)
    check(notify.wait("RELOADING", "1", n=2, timeout=10), "RELOADING=1 after the second SIGHUP")
    check(notify.wait("READY", "1", n=3, timeout=20), "READY=1 after the reload")
    h.wait_for(lambda: "configuration reloaded" in h.read("wimd.log"), 10, "the reload logged")
    check("sources restarted" in h.read("wimd.log"), "the changed source was restarted")
    h.wait_for(lambda: vehicles(h) >= n1 + 2, 60, "vehicles after the reload")
    order = [k for k in notify.keys_in_order() if k in ("READY", "RELOADING", "STOPPING")]
    check(order[:5] == ["READY", "RELOADING", "READY", "RELOADING", "READY"], "notify order %s" % order)
    hist = int(h.sql("SELECT count(*) FROM config_history"))
    check(hist >= 2, "both configurations in config_history: %d" % hist)
    rc = h.stop(wimd)
    check(rc == 0, "SIGTERM: exit status %d" % rc)
    check(h.integrity() == "ok", "archive integrity")
    log("reloads ok, %d vehicles, %d configurations in the history" % (vehicles(h), hist))


if __name__ == "__main__":
    main(test)
