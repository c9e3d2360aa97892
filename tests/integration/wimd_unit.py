#!/usr/bin/env python3
"""wimd_unit.py: the installed unit passes `systemd-analyze verify` (with ExecStart pointing at
the wimd just built, so verify can find it) and `systemd-analyze security --offline=yes` rates it
at most 2.0 (the score is recorded in docs/operations.md)."""
import os
import re
import sys

from wimd_harness import check, log, main


def test(h):
    unit_in = os.path.join(h.build, "systemd", "wimd.service")
    with open(unit_in) as f:
        text = f.read()
    m = re.search(r"^ExecStart=(\S+)/wimd ", text, re.M)
    check(m is not None, "ExecStart runs wimd: %s" % text)
    text = text.replace(m.group(1) + "/wimd", h.wimd)
    unit = h.path("wimd.service")
    with open(unit, "w") as f:
        f.write(text)
    rc, out, err = h.run(["systemd-analyze", "verify", unit])
    # verify also complains about other units on a machine that is not booted with systemd;
    # only what it says about ours counts
    ours = [l for l in (out + err).splitlines() if "wimd.service" in l]
    check(rc == 0 and not ours, "systemd-analyze verify: rc %d\n%s" % (rc, out + err))
    log("systemd-analyze verify: ok")
    rc, out, err = h.run(["systemd-analyze", "security", "--offline=yes", unit])
    m = re.search(r"Overall exposure level for wimd.service: ([0-9.]+)", out + err)
    check(m is not None, "systemd-analyze security --offline=yes: rc %d %s" % (rc, out + err))
    score = float(m.group(1))
    log("systemd-analyze security --offline=yes: %.1f" % score)
    check(score <= 2.0, "exposure %.1f above 2.0" % score)


if __name__ == "__main__":
    main(test)
