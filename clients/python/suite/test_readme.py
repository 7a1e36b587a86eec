"""The README's quickstart is examples/quickstart.py, and prints what the README shows; the
other examples run."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from conftest import Server

PACKAGE = Path(__file__).resolve().parents[1]


def _blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, re.S)


def _run(path: Path, server: Server) -> str:
    env = dict(os.environ, VERSOR_URL=server.url)
    r = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_quickstart(server: Server) -> None:
    readme = (PACKAGE / "README.md").read_text()
    quick = readme.split("## Quickstart", 1)[1]
    code, shown = _blocks(quick, "python")[0], _blocks(quick, "text")[0]
    example = PACKAGE / "examples" / "quickstart.py"
    assert code == example.read_text()
    assert _run(example, server) == shown


def test_async_example(server: Server) -> None:
    out = _run(PACKAGE / "examples" / "async_batches.py", server)
    assert out == "(100000, 3, 3) (100000,) True\n"
