"""Fixtures for the end-to-end tests of embody-server: the real binary on 127.0.0.1, an ephemeral
port, stopped (SIGTERM, then SIGKILL) when each test ends. Pass the binary with --server or
EMBODY_SERVER."""
import os
import pathlib
import signal
import socket
import subprocess
import tempfile
import time
import urllib.request

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


def pytest_addoption(parser):
    parser.addoption("--server", default=os.environ.get("EMBODY_SERVER", ""),
                     help="path to the embody-server binary")


def free_port():
    """A port that was free a moment ago on 127.0.0.1 (for --metrics-listen)."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class LoggedProcess:
    """A child process (self.proc) whose output goes to self.log, a file at self.log_path; stop()
    sends stop_signal, waits stop_timeout_s, then kills it."""
    stop_signal = signal.SIGTERM
    stop_timeout_s = 6

    def log_text(self):
        self.log.flush()
        return self.log_path.read_text(errors="replace")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(self.stop_signal)
            try:
                self.proc.wait(timeout=self.stop_timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


class Server(LoggedProcess):
    def __init__(self, binary, args, env=None):
        self.dir = tempfile.TemporaryDirectory(prefix="embody-e2e-")
        port_file = pathlib.Path(self.dir.name) / "port"
        self.log_path = pathlib.Path(self.dir.name) / "server.log"
        self.log = open(self.log_path, "wb")
        args = list(args)
        self.metrics_port = None
        if "--token-secret" in args and "--metrics-listen" not in args:
            # With tokens required the main port does not serve /metrics (operations.md).
            self.metrics_port = free_port()
            args += ["--metrics-listen", f"127.0.0.1:{self.metrics_port}"]
        cmd = [binary, "--listen", "127.0.0.1", "--port", "0", "--port-file", str(port_file),
               "--mocap-dir", str(REPO / "data/mocap")] + args
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT,
                                     env={**os.environ, **(env or {})}, cwd=REPO)
        deadline = time.time() + 15
        while time.time() < deadline:
            if port_file.exists() and port_file.read_text().strip():
                self.port = int(port_file.read_text())
                break
            if self.proc.poll() is not None:
                raise RuntimeError("server exited early:\n" + self.log_text())
            time.sleep(0.02)
        else:
            self.stop()
            raise RuntimeError("server did not start:\n" + self.log_text())

    @property
    def ws_url(self):
        return f"ws://127.0.0.1:{self.port}/v1/avatar"

    def http(self, path, headers=None, port=None):
        req = urllib.request.Request(f"http://127.0.0.1:{port or self.port}{path}",
                                     headers=headers or {})
        try:
            with urllib.request.urlopen(req, timeout=5) as r:
                return r.status, r.read().decode()
        except urllib.error.HTTPError as e:
            return e.code, e.read().decode()

    def metrics(self, port=None):
        """The server's metrics by name; `port`: a --metrics-listen port instead of the main one."""
        status, text = self.http("/metrics", port=port or self.metrics_port)
        assert status == 200
        values = {}
        for line in text.splitlines():
            if line.startswith("#") or not line.strip():
                continue
            name, _, value = line.rpartition(" ")
            values[name] = float(value)
        return values



@pytest.fixture
def server_binary(request):
    path = request.config.getoption("--server")
    if not path or not os.access(path, os.X_OK):
        pytest.skip("no embody-server binary given (--server or EMBODY_SERVER)")
    return path


@pytest.fixture
def start_server(server_binary):
    started = []

    def start(*args, env=None):
        s = Server(server_binary, args, env)
        started.append(s)
        return s

    yield start
    for s in started:
        s.stop()
    for s in started:
        text = s.log_path.read_text(errors="replace")
        for marker in ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:"):
            assert marker not in text, f"sanitizer report in the server log:\n{text[-4000:]}"
