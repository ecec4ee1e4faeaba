"""Process harness for the end-to-end tests: starts real servers, plants and CLI clients on
loopback, and always cleans up (kills what it started, removes shared-memory segments)."""
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.request

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("MODESHAPER_BUILD", os.path.join(ROOT, "build-service"))
CLI = os.environ.get("MODESHAPER_CLI", os.path.join(BUILD, "clients", "cli", "modeshaper"))
PLANT = os.environ.get("MODESHAPER_PLANT", os.path.join(BUILD, "service", "plant", "modeshaper-plant"))
SERVER = os.environ.get("MODESHAPERD", os.path.join(ROOT, "target", "release", "modeshaperd"))
EXAMPLES = os.path.join(ROOT, "schemas", "examples")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Env:
    """One isolated DDS domain and scratch directory per test run."""

    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="modeshaper-e2e-")
        self.domain = int(os.environ.get("MODESHAPER_DDS_DOMAIN", str(100 + os.getpid() % 100)))
        self.procs = []
        self.vars = dict(os.environ, MODESHAPER_DDS_DOMAIN=str(self.domain))

    def path(self, name):
        return os.path.join(self.dir, name)

    def write(self, name, obj):
        p = self.path(name)
        with open(p, "w") as f:
            f.write(obj if isinstance(obj, str) else json.dumps(obj))
        return p

    def server(self, server_id, store=None, **flags):
        http = free_port()
        args = [SERVER, "--server-id", server_id, "--store", store or self.path(server_id + ".db"),
                "--http", f"127.0.0.1:{http}", "--log", "warn"]
        for k, v in flags.items():
            args += ["--" + k.replace("_", "-"), str(v)]
        p = subprocess.Popen(args, env=self.vars, stdout=subprocess.DEVNULL, stderr=open(self.path(server_id + ".log"), "a"))
        p.http = http
        p.server_id = server_id
        self.procs.append(p)
        wait_for(lambda: http_get(http, "/healthz") is not None, 15, f"server {server_id} health endpoint")
        return p

    def spawn(self, args, **kw):
        p = subprocess.Popen(args, env=self.vars, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
        self.procs.append(p)
        return p

    def finish(self, p, timeout):
        """(stdout, stderr) of a spawned process. One that has not exited after `timeout` s
        fails the test with what it printed, after its threads' stacks are written to the
        test's directory (gdb, when installed: a hang is then diagnosable afterwards)."""
        try:
            return p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            stacks = self.path(f"stacks-{p.pid}.txt")
            if shutil.which("gdb"):
                with open(stacks, "w") as f:
                    subprocess.run(["gdb", "-batch", "-p", str(p.pid), "-ex", "thread apply all bt"],
                                   stdout=f, stderr=subprocess.STDOUT, timeout=60)
            p.kill()
            out, err = p.communicate(timeout=10)
            raise AssertionError(f"{' '.join(p.args)} did not exit within {timeout} s (stacks: {stacks})\n"
                                 f"stdout: {out[-2000:]}\nstderr: {err[-2000:]}")

    def cli(self, *args, timeout=60, input=None):
        r = subprocess.run([CLI, *args], env=self.vars, capture_output=True, text=True, timeout=timeout, input=input)
        return r

    def cleanup(self):
        for p in self.procs:
            if p.poll() is None:
                p.kill()
                p.wait(10)
        subprocess.run(["fastdds", "shm", "clean"], capture_output=True, timeout=30)


def http_get(port, path):
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=2) as r:
            return r.read().decode()
    except Exception:
        return None


def metric(port, name):
    text = http_get(port, "/metrics") or ""
    for line in text.splitlines():
        if line.startswith(name + " ") or line.startswith(name + "{") and line.split(" ")[0] == name:
            return float(line.split()[-1])
    return None


def wait_for(pred, seconds, what):
    end = time.time() + seconds
    while time.time() < end:
        if pred():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {seconds} s waiting for {what}")


def strip_volatile(doc):
    """A result without what differs between two runs of the same job: the wall time."""
    doc = dict(doc)
    doc.pop("wall_time_s", None)
    return doc


def same_result(a, b, rel=1e-9, path=""):
    """Equal documents, numbers within `rel` (relative) + 1e-12 (absolute, for rounding-level
    figures such as residuals): the server's engine (the shared C ABI
    library) and `modeshaper run` (static) can differ in the last bits of a reduction. Returns
    the first differing path, or None. Text that merely prints numbers is compared by its words."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return path + " keys " + str(sorted(set(a) ^ set(b)))
        for k in a:
            d = same_result(a[k], b[k], rel, path + "/" + k)
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return path + " length"
        for i, (x, y) in enumerate(zip(a, b)):
            d = same_result(x, y, rel, f"{path}/{i}")
            if d:
                return d
        return None
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return None if abs(a - b) <= rel * max(abs(a), abs(b)) + 1e-12 else f"{path}: {a} != {b}"
    if isinstance(a, str) and isinstance(b, str) and path.startswith("/result/summary"):
        return None if a.split()[:3] == b.split()[:3] else f"{path}: {a!r} != {b!r}"
    return None if a == b else f"{path}: {a!r} != {b!r}"
