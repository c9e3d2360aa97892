#!/usr/bin/env python3
"""wimd_config.py: configuration errors and the command line: --check-config prints "ok" or the
file:line:column of the first error (exit 78), a broken configuration at start exits 78 with
file:line:column on stderr and never reports READY, --version, --help, bad usage (64)."""
import re

from wimd_harness import check, log, main


def test(h):
    good = h.write_config("good.yaml", [{"name": "rig", "kind": "sim", "scenario": h.root + "/config/scenarios/traffic.yaml"}])
    rc, out, err = h.run([h.wimd, "--check-config", good])
    check(rc == 0 and out.strip() == "ok", "--check-config on a good file: rc %d, %r %r" % (rc, out, err))

    # an error at a known place: the daemon section is the last line of the file
    with open(good) as f:
        text = f.read()
    lines = text.rstrip("\n").split("\n")
    check(lines[-1].startswith("daemon:"), "the generated configuration ends with the daemon section")
    lines[-1] = "daemon: {status_interval_s: 1, no_such_key: 3}"
    bad = h.path("bad.yaml")
    with open(bad, "w") as f:
        f.write("\n".join(lines) + "\n")
    want_line = len(lines)
    col = lines[-1].index("no_such_key") + 1

    rc, out, err = h.run([h.wimd, "--check-config", bad])
    check(rc == 78, "--check-config on a bad file exits 78, got %d" % rc)
    m = re.search(re.escape(bad) + r":(\d+):(\d+): (.*)", err)
    check(m is not None, "file:line:column on stderr: %r" % err)
    check(int(m.group(1)) == want_line and int(m.group(2)) == col,
          "error at %s:%s, expected %d:%d (%s)" % (m.group(1), m.group(2), want_line, col, m.group(3)))
    check("no_such_key" in m.group(3), "the message names the key: %r" % m.group(3))
    log("check-config: %s" % err.strip())

    # the same at start-up: exit 78, the position in the log, no READY
    notify = h.start_notify()
    p = h.start_wimd(bad, err="start-bad.log", wait_ready=False)
    rc = p.wait(timeout=20)
    check(rc == 78, "wimd with a bad configuration exits 78, got %d" % rc)
    check(re.search(re.escape(bad) + r":%d:%d: " % (want_line, col), h.read("start-bad.log")),
          "file:line:column in wimd's stderr: %r" % h.read("start-bad.log"))
    check(notify.count("READY") == 0, "no READY=1 with a bad configuration")

    # a YAML syntax error and a missing file are configuration errors too
    with open(h.path("syntax.yaml"), "w") as f:
        f.write("station: {id: X\nlanes: [\n")
    rc, out, err = h.run([h.wimd, "--check-config", h.path("syntax.yaml")])
    check(rc == 78 and re.search(r"syntax\.yaml:\d+:\d+: ", err), "YAML syntax error: rc %d %r" % (rc, err))
    rc, out, err = h.run([h.wimd, "--config", h.path("missing.yaml")])
    check(rc == 78 and "missing.yaml" in err, "missing file: rc %d %r" % (rc, err))

    # a scenario that does not load is a configuration error too, found by --check-config
    with open(h.root + "/config/scenarios/traffic.yaml") as f:
        scen = f.read().replace("vehicle_dir: ../vehicles", "vehicle_dir: " + h.root + "/config/vehicles")
    scen = scen.rstrip("\n") + "\nno_such_scenario_key: 1\n"
    with open(h.path("broken-scenario.yaml"), "w") as f:
        f.write(scen)
    sline = scen.rstrip("\n").count("\n") + 1
    cfg = h.write_config("sim.yaml", [{"name": "rig", "kind": "sim", "scenario": h.path("broken-scenario.yaml")}])
    rc, out, err = h.run([h.wimd, "--check-config", cfg])
    check(rc == 78 and re.search(r"broken-scenario\.yaml:%d:1: " % sline, err),
          "a broken scenario: rc %d %r" % (rc, err))
    p = h.start_wimd(cfg, err="start-scenario.log", wait_ready=False)
    check(p.wait(timeout=20) == 78, "wimd with a broken scenario exits 78, got %d" % p.returncode)

    rc, out, err = h.run([h.wimd, "--version"])
    check(rc == 0 and re.match(r"wimd \d+\.\d+\.\d+", out), "--version: %r" % out)
    rc, out, err = h.run([h.wimd, "--help"])
    check(rc == 0 and "--check-config" in out, "--help: %r" % out)
    rc, out, err = h.run([h.wimd, "--no-such-option"])
    check(rc == 64, "bad option exits 64, got %d" % rc)


if __name__ == "__main__":
    main(test)
