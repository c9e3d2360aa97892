"""wimd_harness.py: what the wimd integration tests share: a temporary directory, processes that
are stopped by PID when the test ends (whatever happens), free ports, a private mosquitto on
127.0.0.1, an sd_notify socket that records what wimd tells systemd, configurations built from
config/demo.yaml's station and lanes, and readers for the three outputs (DDS through
wim-listen, MQTT through mosquitto_sub, the archive through sqlite3)."""

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import fcntl



def bench_scenario(root, four_lanes):
    """(path, sample_rate_hz, frame_samples) of the benchmarks' traffic scenario: the rig's two
    lanes (config/scenarios/traffic.yaml) or the 4-lane real-time target (bench-4lane.yaml)."""
    path = os.path.join(root, "config", "scenarios", "bench-4lane.yaml" if four_lanes else "traffic.yaml")
    text = open(path).read()
    rate_hz = int(re.search(r"(?m)^sample_rate_hz:\s*(\d+)", text).group(1))
    frame = int(re.search(r"(?m)^frame_samples:\s*(\d+)", text).group(1))
    return path, rate_hz, frame


def claim_dds_domain():
    """A DDS domain (100..219) no other test on this machine holds: an exclusive lock on
    /tmp/wim-test-dds-<domain>.lock, released when the process ends."""
    for i in range(120):
        d = 100 + (os.getpid() + i) % 120
        f = open("/tmp/wim-test-dds-%d.lock" % d, "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return d, f
        except OSError:
            f.close()
    raise RuntimeError("no free DDS domain in 100..219")

class TestFailure(Exception):
    pass


def check(cond, what):
    if not cond:
        raise TestFailure(what)


def log(msg):
    print("[%7.2f] %s" % (time.monotonic() - _T0, msg), flush=True)


_T0 = time.monotonic()


class Notify:
    """An sd_notify socket: wimd sends READY=1, STATUS=..., WATCHDOG=1 ... here."""

    def __init__(self, path):
        self.path = path
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(path)
        self.sock.settimeout(0.2)
        self.messages = []  # (monotonic time, {key: value})
        self.lock = threading.Lock()
        self.stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop:
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            kv = {}
            for line in data.decode("utf-8", "replace").split("\n"):
                if "=" in line:
                    k, v = line.split("=", 1)
                    kv[k] = v
            with self.lock:
                self.messages.append((time.monotonic(), kv))

    def count(self, key, value=None):
        with self.lock:
            return sum(1 for _, kv in self.messages if key in kv and (value is None or kv[key] == value))

    def keys_in_order(self):
        with self.lock:
            return [k for _, kv in self.messages for k in kv if k != "STATUS"]

    def last(self, key):
        with self.lock:
            for _, kv in reversed(self.messages):
                if key in kv:
                    return kv[key]
        return None

    def wait(self, key, value=None, n=1, timeout=20):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.count(key, value) >= n:
                return True
            time.sleep(0.05)
        return False

    def close(self):
        self.stop = True
        self.sock.close()


class Harness:
    def __init__(self, name, build_dir, source_root):
        self.name = name
        self.build = os.path.abspath(build_dir)
        self.root = os.path.abspath(source_root)
        self.tmp = tempfile.mkdtemp(prefix="wimd-%s-" % name)
        self.procs = []
        self.wimd = os.path.join(self.build, "daemon", "wimd")
        self.wim_sim = os.path.join(self.build, "tools", "wim-sim")
        self.wim_listen = os.path.join(self.build, "tools", "wim-listen")
        self.wim_process = os.path.join(self.build, "tools", "wim-process")
        # a DDS domain and topic prefix of our own, so that tests running in parallel (and a
        # demo or a benchmark on the same machine) never see each other's samples: the domain
        # is held by a lock file for the test's lifetime, the prefix is unique to this process
        self.domain, self._domain_lock = claim_dds_domain()
        self.dds_prefix = "t%d_" % os.getpid()
        self.env = dict(os.environ)
        self.env["CYCLONEDDS_URI"] = "file://" + os.path.join(self.root, "config", "cyclonedds.xml")
        for k in ("NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID", "JOURNAL_STREAM", "INVOCATION_ID"):
            self.env.pop(k, None)
        self.notify = None

    # ---- processes ----

    def spawn(self, args, out=None, err=None, env=None):
        """Start a process; out/err are file names in tmp (or None: discard)."""
        fo = open(os.path.join(self.tmp, out), "wb") if out else subprocess.DEVNULL
        fe = open(os.path.join(self.tmp, err), "wb") if err else subprocess.DEVNULL
        p = subprocess.Popen(args, stdout=fo, stderr=fe, stdin=subprocess.DEVNULL, env=env or self.env,
                             cwd=self.tmp)
        self.procs.append(p)
        return p

    def run(self, args, timeout=120, env=None):
        r = subprocess.run(args, capture_output=True, env=env or self.env, cwd=self.tmp, timeout=timeout)
        return r.returncode, r.stdout.decode("utf-8", "replace"), r.stderr.decode("utf-8", "replace")

    def stop(self, p, sig=signal.SIGTERM, timeout=30):
        """Signal one of our processes by PID and wait for it; its exit status."""
        if p.poll() is None:
            os.kill(p.pid, sig)
            try:
                p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait()
                raise TestFailure("pid %d (%s) did not stop within %d s" % (p.pid, p.args[0], timeout))
        return p.returncode

    def close(self, ok):
        for p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.kill(p.pid, signal.SIGTERM)
                    p.wait(timeout=10)
                except (subprocess.TimeoutExpired, ProcessLookupError):
                    try:
                        os.kill(p.pid, signal.SIGKILL)
                        p.wait(timeout=5)
                    except (ProcessLookupError, subprocess.TimeoutExpired):
                        pass
        if self.notify:
            self.notify.close()
        if ok and not os.environ.get("WIM_KEEP_TMP"):
            shutil.rmtree(self.tmp, ignore_errors=True)
        else:
            print("kept %s" % self.tmp)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def read(self, name):
        try:
            with open(self.path(name), "r", encoding="utf-8", errors="replace") as f:
                return f.read()
        except FileNotFoundError:
            return ""

    def wait_for(self, pred, timeout, what, poll=0.1):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if pred():
                return
            time.sleep(poll)
        raise TestFailure("timed out after %.0f s waiting for %s" % (timeout, what))

    # ---- ports and peers ----

    @staticmethod
    def free_port(kind=socket.SOCK_STREAM):
        s = socket.socket(socket.AF_INET, kind)
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        s.close()
        return port

    def mosquitto(self, port):
        conf = self.path("mosquitto-%d.conf" % port)
        with open(conf, "w") as f:
            f.write("listener %d 127.0.0.1\nallow_anonymous true\npersistence false\n" % port)
        p = self.spawn(["mosquitto", "-c", conf], err="mosquitto-%d.log" % port)

        def up():
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                return True
            except OSError:
                return False

        self.wait_for(up, 10, "mosquitto on port %d" % port)
        return p

    def mqtt_subscriber(self, port, out, topic="wim/+/+/vehicle"):
        """mosquitto_sub writing payloads to out; returns once it is subscribed."""
        p = self.spawn(["mosquitto_sub", "-h", "127.0.0.1", "-p", str(port), "-q", "1", "-t", topic, "-t",
                        "wimtest/sync"], out=out, err=out + ".err")
        # a message on the sync topic comes back only once the subscription is in place
        n = 0

        def synced():
            nonlocal n
            n += 1
            subprocess.run(["mosquitto_pub", "-h", "127.0.0.1", "-p", str(port), "-t", "wimtest/sync", "-m",
                            "sync-%d" % n], env=self.env, timeout=10)
            return "sync-" in self.read(out)

        self.wait_for(synced, 10, "mosquitto_sub to subscribe", poll=0.2)
        return p

    def dds_listener(self, out, rx_time=False):
        """wim-listen writing vehicles to out; rx_time: each line starts with its receive time."""
        p = self.spawn([self.wim_listen, "-d", str(self.domain), "--prefix", self.dds_prefix, "-v"]
                       + (["--rx-time"] if rx_time else []),
                       out=out, err=out + ".err")
        time.sleep(0.3)
        check(p.poll() is None, "wim-listen exited: " + self.read(out + ".err"))
        return p

    def start_notify(self):
        self.notify = Notify(self.path("notify.sock"))
        return self.notify

    def start_wimd(self, config, err="wimd.log", watchdog_usec=None, wait_ready=True):
        env = dict(self.env)
        if self.notify:
            env["NOTIFY_SOCKET"] = self.notify.path
        if watchdog_usec:
            env["WATCHDOG_USEC"] = str(watchdog_usec)
        p = self.spawn([self.wimd, "--config", config], err=err, env=env)
        if wait_ready:
            check(self.notify is not None, "start_notify first")

            def ready():
                if p.poll() is not None:
                    raise TestFailure("wimd exited with %d: %s" % (p.returncode, self.read(err)[-2000:]))
                return self.notify.count("READY", "1") > 0

            self.wait_for(ready, 30, "READY=1 from wimd")
        return p

    # ---- configurations ----

    def station_and_lanes(self, station=None):
        """config/demo.yaml's station and lanes (the channel map of the rig's streams), or those
        of another station file in config/ (everything from station: on, up to sources: if any)."""
        with open(os.path.join(self.root, "config", station or "demo.yaml")) as f:
            text = f.read()
        start = text.index("station:")
        end = text.find("\nsources:")
        return text[start:end if end >= 0 else len(text)].rstrip() + "\n"

    def write_config(self, name, sources, mqtt_port=None, archive="archive.sqlite", extra="", level="debug",
                     status_s=1.0, mqtt_extra="", archive_extra="", station=None):
        lines = [self.station_and_lanes(station), "sources:"]
        for s in sources:
            lines.append("  - {" + ", ".join("%s: %s" % (k, v) for k, v in s.items()) + "}")
        lines.append("outputs:")
        lines.append("  dds: {enabled: true, domain_id: %d, topic_prefix: %s}" % (self.domain, self.dds_prefix))
        if mqtt_port:
            lines.append("  mqtt: {enabled: true, host: 127.0.0.1, port: %d, reconnect_min_s: 0.5, "
                         "reconnect_max_s: 1%s}" % (mqtt_port, mqtt_extra))
        lines.append("archive: {path: %s, batch_max_s: 0.1%s}" % (self.path(archive), archive_extra))
        lines.append("logging: {level: %s, target: stderr}" % level)
        lines.append("daemon: {status_interval_s: %g}" % status_s)
        if extra:
            lines.append(extra)
        path = self.path(name)
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        return path

    # ---- captures and expectations ----

    def capture(self, name, duration_s, seed):
        out = self.path(name)
        rc, _, err = self.run([self.wim_sim, "traffic", "--duration", str(duration_s), "--seed", str(seed), "-o",
                               out], timeout=300)
        check(rc == 0, "wim-sim traffic failed: " + err)
        return out

    def expected(self, capture, config):
        """wim-process on the capture: the records wimd must produce, by record id."""
        rc, out, err = self.run([self.wim_process, capture, "--config", config], timeout=300)
        check(rc == 0, "wim-process failed (%d): %s" % (rc, err))
        return records_by_id(out.splitlines(), "wim-process")

    # ---- outputs ----

    def archive_records(self, archive="archive.sqlite"):
        rc, out, err = self.run(["sqlite3", "-readonly", self.path(archive), "SELECT json FROM vehicles ORDER BY t_ns"])
        check(rc == 0, "sqlite3: " + err)
        return records_by_id(out.splitlines(), "archive")

    def integrity(self, archive="archive.sqlite"):
        rc, out, err = self.run(["sqlite3", "-readonly", self.path(archive), "PRAGMA integrity_check"])
        check(rc == 0, "sqlite3: " + err)
        return out.strip()

    def sql(self, query, archive="archive.sqlite"):
        rc, out, err = self.run(["sqlite3", "-readonly", self.path(archive), query])
        check(rc == 0, "sqlite3: " + err)
        return out.strip()

    def lines_by_id(self, name, what):
        return records_by_id([strip_rx(l) for l in self.read(name).splitlines() if strip_rx(l).startswith("{")],
                             what)

    def rx_times(self, name):
        """{record_id: receive time in ns} of a wim-listen --rx-time output (the first receipt)."""
        rx = {}
        for line in self.read(name).splitlines():
            head, _, rest = line.partition(" ")
            if head.isdigit() and rest.startswith("{") and '"record_id"' in rest:
                rid = json.loads(rest)["record_id"]
                rx.setdefault(rid, int(head))
        return rx

    def traces(self, log_name):
        """{record_id: {key: int}} from wimd's debug trace lines (daemon/process.c on_vehicle): the
        frame whose arrival completed each record, its data time and when it was received."""
        out = {}
        for line in self.read(log_name).splitlines():
            i = line.find("[proc] trace: ")
            if i < 0:
                continue
            kv = dict(f.split("=", 1) for f in line[i + len("[proc] trace: "):].split())
            rid = kv.pop("record")
            out[rid] = {k: int(v) for k, v in kv.items()}
        return out


def strip_rx(line):
    """A wim-listen --rx-time line without its leading receive time."""
    head, _, rest = line.partition(" ")
    return rest if head.isdigit() else line


def records_by_id(lines, what, allow_duplicates=True):
    """{record_id: json line}; a record seen twice (at least once delivery) must be identical."""
    recs = {}
    for line in lines:
        line = line.strip()
        if not line.startswith("{"):
            continue
        r = json.loads(line)
        if "record_id" not in r:
            continue
        rid = r["record_id"]
        if rid in recs:
            check(allow_duplicates, "%s: record %s twice" % (what, rid))
            check(recs[rid] == line, "%s: record %s delivered twice with different content" % (what, rid))
        recs[rid] = line
    return recs


def same_records(a, an, b, bn):
    """Fail with the first difference between two {record_id: json} sets."""
    missing = sorted(set(a) - set(b))
    extra = sorted(set(b) - set(a))
    check(not missing, "%d records of %s missing in %s, first %s" % (len(missing), an, bn, missing[:3]))
    check(not extra, "%d records in %s not in %s, first %s" % (len(extra), bn, an, extra[:3]))
    for rid in a:
        if a[rid] != b[rid]:
            raise TestFailure("record %s differs between %s and %s:\n  %s\n  %s" % (rid, an, bn, a[rid], b[rid]))


def main(test_fn):
    """Run test_fn(harness) with argv = [build_dir, source_root]; exit 0 or 1; always clean up."""
    name = os.path.basename(sys.argv[0]).replace(".py", "")
    h = Harness(name, sys.argv[1], sys.argv[2])
    ok = False
    try:
        test_fn(h)
        ok = True
    except TestFailure as e:
        print("FAIL: %s" % e, flush=True)
    finally:
        h.close(ok)
        if not ok:
            for f in sorted(os.listdir(h.tmp)) if os.path.isdir(h.tmp) else []:
                if f.endswith(".log"):
                    print("---- %s (tail)" % f)
                    print("\n".join(h.read(f).splitlines()[-40:]))
    print("ok" if ok else "failed", flush=True)
    sys.exit(0 if ok else 1)
