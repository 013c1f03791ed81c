"""The server-side figures the fault tests assert on: open file descriptors and RSS from /proc,
and the metrics and room list over HTTP. Also starts embody-server for the command-line tools,
with the e2e suite's launcher (tests/server/e2e/conftest.py: 127.0.0.1, an ephemeral port)."""
import importlib.util
import json
import os
import pathlib
import time
import urllib.request

HERE = pathlib.Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("embody_e2e_fixtures", HERE.parent / "e2e" / "conftest.py")
e2e_fixtures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(e2e_fixtures)
Server = e2e_fixtures.Server


def fd_count(pid):
    return len(os.listdir(f"/proc/{pid}/fd"))


def rss_bytes(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmRSS")


def http_get(port, path, timeout=5.0):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=timeout) as r:
        return r.read().decode()


def metrics(port):
    values = {}
    for line in http_get(port, "/metrics").splitlines():
        if line.startswith("#") or not line.strip():
            continue
        name, _, value = line.rpartition(" ")
        values[name] = float(value)
    return values


def rooms(port):
    return json.loads(http_get(port, "/v1/rooms"))


def wait_for(predicate, timeout, interval=0.05):
    """Polls `predicate` until it returns a true value or `timeout` seconds pass; returns the
    last value."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() >= deadline:
            return value
        time.sleep(interval)


_TCP_STATES = {"01": "ESTABLISHED", "02": "SYN_SENT", "03": "SYN_RECV", "04": "FIN_WAIT1",
               "05": "FIN_WAIT2", "06": "TIME_WAIT", "07": "CLOSE", "08": "CLOSE_WAIT",
               "09": "LAST_ACK", "0A": "LISTEN", "0B": "CLOSING"}


def fd_kinds(pid):
    """What the process's descriptors are: TCP sockets by state (from /proc/net/tcp*), other
    kinds by their link's prefix. For a failure message."""
    states = {}
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            with open(table) as f:
                next(f)
                for line in f:
                    fields = line.split()
                    states[fields[9]] = _TCP_STATES.get(fields[3], fields[3])
        except OSError:
            pass
    kinds = {}
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            kind = "tcp " + states.get(link[8:-1], "(not tcp)")
        else:
            kind = link.split(":", 1)[0] if ":" in link else link.rsplit("/", 1)[0]
        kinds[kind] = kinds.get(kind, 0) + 1
    return kinds
