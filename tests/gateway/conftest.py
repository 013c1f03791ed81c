"""Fixtures of the gateway test: embody-servers on 127.0.0.1 (the end-to-end suite's harness,
tests/server/e2e/conftest.py) and Debian's nginx rendered from docker/nginx/embody-gateway.conf.in.
Pass the binaries with --server / EMBODY_SERVER and --nginx / EMBODY_NGINX (default: nginx on PATH,
else /usr/sbin/nginx)."""
import importlib.util
import os
import pathlib
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
TEMPLATE = REPO / "docker/nginx/embody-gateway.conf.in"
RENDER = REPO / "docker/nginx/render-gateway-conf"


def _load_e2e_harness():
    spec = importlib.util.spec_from_file_location(
        "embody_e2e_harness", REPO / "tests/server/e2e/conftest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


HARNESS = _load_e2e_harness()
Server = HARNESS.Server
free_port = HARNESS.free_port


def pytest_addoption(parser):
    parser.addoption("--server", default=os.environ.get("EMBODY_SERVER", ""),
                     help="path to the embody-server binary")
    parser.addoption("--nginx", default=os.environ.get("EMBODY_NGINX", ""),
                     help="path to the nginx binary (Debian package nginx)")


class Gateway(HARNESS.LoggedProcess):
    """nginx with the gateway configuration, on a free 127.0.0.1 port, in a private prefix."""

    stop_signal = signal.SIGQUIT  # graceful: workers finish, then exit
    stop_timeout_s = 5

    def __init__(self, nginx, upstreams):
        self.dir = tempfile.TemporaryDirectory(prefix="embody-gateway-")
        prefix = pathlib.Path(self.dir.name)
        self.port = free_port()
        self.conf = prefix / "embody-gateway.conf"
        subprocess.run([str(RENDER), str(TEMPLATE), str(self.conf), f"127.0.0.1:{self.port}",
                        *upstreams], check=True)
        self.log_path = prefix / "nginx.log"
        self.log = open(self.log_path, "wb")
        # `daemon off`: the process is ours to stop; -e: errors before the config's error_log.
        self.proc = subprocess.Popen(
            [nginx, "-p", str(prefix), "-c", str(self.conf), "-e", "stderr", "-g", "daemon off;"],
            stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.time() + 10
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError("nginx exited during start-up:\n" + self.log_text())
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/gateway/healthz",
                                            timeout=1) as r:
                    if r.status == 200:
                        return
            except OSError:
                time.sleep(0.05)
        self.stop()
        raise RuntimeError("nginx did not answer /gateway/healthz within 10 s:\n" + self.log_text())

    @property
    def base_url(self):
        return f"ws://127.0.0.1:{self.port}"



@pytest.fixture
def server_binary(request):
    path = request.config.getoption("--server")
    if not path or not os.access(path, os.X_OK):
        pytest.fail(f"no embody-server binary at '{path}' (--server or EMBODY_SERVER)")
    return path


@pytest.fixture
def nginx_binary(request):
    path = (request.config.getoption("--nginx") or shutil.which("nginx")
            or ("/usr/sbin/nginx" if os.access("/usr/sbin/nginx", os.X_OK) else ""))
    if not path or not os.access(path, os.X_OK):
        # Never a skip: scripts/bootstrap installs it (scripts/versions.env).
        pytest.fail("nginx not found: install Debian package nginx (run scripts/bootstrap)")
    return path


@pytest.fixture
def start_server(server_binary):
    started = []

    def start(*args):
        s = Server(server_binary, args)
        started.append(s)
        return s

    yield start
    for s in started:
        s.stop()


@pytest.fixture
def start_gateway(nginx_binary):
    started = []

    def start(upstreams):
        g = Gateway(nginx_binary, upstreams)
        started.append(g)
        return g

    yield start
    for g in started:
        g.stop()
