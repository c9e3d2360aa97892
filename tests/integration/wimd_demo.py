#!/usr/bin/env python3
"""wimd_demo.py: tools/demo --duration runs the whole demo (private broker, wimd on live
simulated traffic, the vehicle printer), prints vehicles as they pass and the lines on how to
watch them, stops by itself with status 0 and leaves none of its processes behind."""
import os
import re
import subprocess

from wimd_harness import check, log, main


def test(h):
    demo = os.path.join(h.root, "tools", "demo")
    state = h.path("demo-state")
    r = subprocess.run([demo, "--duration", "40", "--build", h.build, "--state", state], capture_output=True,
                       timeout=170, env=h.env)
    out = r.stdout.decode("utf-8", "replace")
    check(r.returncode == 0, "tools/demo exit status %d:\n%s\n%s" % (r.returncode, out, r.stderr.decode()))
    check("wim-listen" in out and "mosquitto_sub -h 127.0.0.1 -p" in out, "how to watch: %s" % out)
    rows = [l for l in out.splitlines() if re.match(r"\d\d:\d\d:\d\d +[12] ", l)]
    check(len(rows) >= 3, "vehicles printed as they pass:\n%s" % out)
    log("%d vehicles printed, e.g. %s" % (len(rows), rows[0]))
    check(os.path.exists(os.path.join(state, "demo-archive.sqlite")), "the archive in the state directory")
    pids = re.findall(r"PID (\d+)", out)
    for pid in pids:
        check(not os.path.exists("/proc/%s" % pid), "wimd (PID %s) is gone" % pid)


if __name__ == "__main__":
    main(test)
