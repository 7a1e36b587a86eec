"""Fixtures of the versor-client suite: real release servers on free loopback ports.

* `server` — `versor serve` with its defaults; `small_server` — with `--max-items 7`, for the
  chunking; `auth_server` — with `--auth-tokens-file` (token `s3cret`). Each is started once per
  session and stopped (SIGTERM) at its end; readiness is polled at `GET /readyz`.
* `client` — a `versor.Client` of `server`.

The binary is `$VERSOR_BIN`, default `target/release/versor` of the repository.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest

import versor

REPO = Path(__file__).resolve().parents[3]
VECTORS = REPO / "vectors"
sys.path.insert(0, str(VECTORS / "gen"))


def versor_bin() -> str:
    return os.environ.get("VERSOR_BIN") or str(REPO / "target" / "release" / "versor")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class Server:
    url: str
    proc: subprocess.Popen[bytes]
    log: Path
    args: list[str]
    http_port: int

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(timeout=30)


def start_server(*extra: str, http_port: int | None = None) -> Server:
    http_port = http_port or free_port()
    log = Path(tempfile.mkstemp(prefix="versor-pyclient-", suffix=".log")[1])
    args = [versor_bin(), "serve", "--http-addr", f"127.0.0.1:{http_port}",
            "--grpc-addr", f"127.0.0.1:{free_port()}", *extra]
    proc = subprocess.Popen(args, stdout=log.open("wb"), stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{http_port}"
    server = Server(url, proc, log, args, http_port)
    wait_ready(server)
    return server


def wait_ready(server: Server, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if server.proc.poll() is not None:
            raise RuntimeError(f"versor serve exited {server.proc.returncode}:\n"
                               f"{server.log.read_text()}")
        try:
            if httpx.get(f"{server.url}/readyz", timeout=1.0).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.02)  # polling interval while waiting for the event, not a fixed wait
    raise RuntimeError(f"{server.url} not ready after {timeout} s:\n{server.log.read_text()}")


@pytest.fixture(scope="session")
def server() -> Iterator[Server]:
    s = start_server()
    yield s
    s.stop()


@pytest.fixture(scope="session")
def small_server() -> Iterator[Server]:
    s = start_server("--max-items", "7")
    yield s
    s.stop()


TOKEN = "s3cret"


@pytest.fixture(scope="session")
def auth_server() -> Iterator[Server]:
    tokens = Path(tempfile.mkstemp(prefix="versor-tokens-")[1])
    tokens.write_text(TOKEN + "\n")
    s = start_server("--auth-tokens-file", str(tokens))
    yield s
    s.stop()


@pytest.fixture(scope="session")
def client(server: Server) -> Iterator[versor.Client]:
    with versor.Client(server.url) as c:
        yield c


@pytest.fixture(scope="session")
def ops_table() -> dict[str, Any]:
    """`versor ops --json` of the binary under test, by operation name."""
    out = subprocess.run([versor_bin(), "ops", "--json"], check=True, capture_output=True,
                         text=True).stdout
    return {op["name"]: op for op in json.loads(out)["operations"]}


def corpus() -> list[tuple[str, str, dict[str, Any]]]:
    """(test id, op, test) of every vector of vectors/*.json, in file order."""
    out = []
    for path in sorted(VECTORS.glob("*.json")):
        doc = json.loads(path.read_text())
        for t in doc["tests"]:
            out.append((t["id"], t.get("op", doc["op"]), t))
    return out
