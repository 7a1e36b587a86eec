"""Fixtures of the Python gRPC client check.

* ``pb`` — stubs generated from ``proto/`` by grpcio-tools into a temporary directory (no system
  protoc, nothing checked in), imported as ``versor_pb2`` / ``versor_pb2_grpc``.
* ``channel`` — a channel to the server at ``$VERSOR_GRPC_TARGET`` (``host:port``) when it is set
  (``scripts/grpc-clients.sh`` starts one server for both client suites); otherwise this suite
  starts ``versor serve`` itself (``$VERSOR_BIN``, default ``$CARGO_TARGET_DIR/debug/versor`` or
  ``target/debug/versor``) on a free port and stops it afterwards.
* ``http_url`` — the HTTP door of the same server: ``$VERSOR_HTTP_URL`` (required with
  ``$VERSOR_GRPC_TARGET``), or the one the suite started.
"""

import importlib
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import grpc
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_tools import protoc

REPO = Path(__file__).resolve().parents[2]

# The versor-client package beside this suite (pyproject.toml, src/versor, suite/) has its own
# suite and venv (scripts/python-client/ci.sh): not collected here.
collect_ignore = ["suite", "src", "examples", "gen.py"]
PROTO_DIR = REPO / "proto"


@pytest.fixture(scope="session")
def pb():
    out = tempfile.mkdtemp(prefix="versor-pb-")
    well_known = Path(protoc.__file__).parent / "_proto"
    args = [
        "grpc_tools.protoc",
        f"-I{PROTO_DIR}",
        f"-I{well_known}",
        f"--python_out={out}",
        f"--grpc_python_out={out}",
        str(PROTO_DIR / "versor" / "v1" / "versor.proto"),
    ]
    if protoc.main(args) != 0:
        raise RuntimeError(f"grpc_tools.protoc failed: {args}")
    sys.path.insert(0, out)
    pb2 = importlib.import_module("versor.v1.versor_pb2")
    grpc_mod = importlib.import_module("versor.v1.versor_pb2_grpc")
    return pb2, grpc_mod


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _versor_bin():
    if os.environ.get("VERSOR_BIN"):
        return os.environ["VERSOR_BIN"]
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return str(target / "debug" / "versor")


def _wait_serving(target, timeout=30.0):
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        try:
            with grpc.insecure_channel(target) as ch:
                resp = health_pb2_grpc.HealthStub(ch).Check(
                    health_pb2.HealthCheckRequest(service=""), timeout=1
                )
                if resp.status == health_pb2.HealthCheckResponse.SERVING:
                    return
        except grpc.RpcError as e:  # not up yet
            last = e
        time.sleep(0.1)
    raise RuntimeError(f"no SERVING gRPC server at {target}: {last}")


@pytest.fixture(scope="session")
def endpoints():
    """(gRPC target ``host:port``, HTTP base URL) of one ``versor serve`` serving both doors."""
    if os.environ.get("VERSOR_GRPC_TARGET"):
        t = os.environ["VERSOR_GRPC_TARGET"]
        http = os.environ.get("VERSOR_HTTP_URL")
        if not http:
            raise RuntimeError(
                "VERSOR_GRPC_TARGET is set but VERSOR_HTTP_URL is not: the batch checks compare "
                "the gRPC answers with the HTTP ones of the same server"
            )
        _wait_serving(t)
        yield t, http.rstrip("/")
        return
    t = f"127.0.0.1:{_free_port()}"
    h = f"127.0.0.1:{_free_port()}"
    proc = subprocess.Popen([_versor_bin(), "serve", "--http-addr", h, "--grpc-addr", t])
    try:
        _wait_serving(t)
        yield t, f"http://{h}"
    finally:
        proc.terminate()
        proc.wait(timeout=30)


@pytest.fixture(scope="session")
def target(endpoints):
    return endpoints[0]


@pytest.fixture(scope="session")
def http_url(endpoints):
    return endpoints[1]


@pytest.fixture(scope="session")
def channel(target):
    with grpc.insecure_channel(target) as ch:
        yield ch


@pytest.fixture(scope="session")
def stub(pb, channel):
    return pb[1].VersorServiceStub(channel)
