"""The generated methods cannot drift from the server: `gen.py --check` regenerates
src/versor/_ops.py from the binary's `versor ops --json` and fails on any difference, and the
running server's OpenAPI document may not name an operation the client lacks."""

from __future__ import annotations

import inspect
import subprocess
import sys
from pathlib import Path

from conftest import versor_bin

import versor

PACKAGE = Path(__file__).resolve().parents[1]


def test_generated_file_is_what_gen_py_writes() -> None:
    r = subprocess.run([sys.executable, str(PACKAGE / "gen.py"), "--check", "--bin", versor_bin()],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_installed_ops_are_the_committed_ones() -> None:
    # the wheel under test carries the committed file, not an older one
    installed = Path(inspect.getfile(versor._ops)).read_text()
    assert installed == (PACKAGE / "src" / "versor" / "_ops.py").read_text()


def test_the_server_has_no_operation_the_client_lacks(client: versor.Client) -> None:
    server_ops = client.server_operations()
    assert len(server_ops) >= 51
    missing = sorted(set(server_ops) - set(versor.OPS))
    assert not missing, f"the server has operations this client lacks: {missing}"
    for op in server_ops:
        assert callable(getattr(versor.Client, op, None)), op
        assert inspect.iscoroutinefunction(getattr(versor.AsyncClient, op)), op
