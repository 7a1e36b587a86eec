#!/usr/bin/env bash
# The versor-client package (clients/python, issue 33), for .ci/run: build its wheel in a fresh
# venv, install the wheel into another fresh venv with the test dependencies, then
# `mypy --strict` on the package and on its examples (these against the installed wheel, so its
# py.typed is what is checked), and the pytest suite (clients/python/suite) against the release
# binary, which starts its own servers on free loopback ports.
#
# Environment:
#   VERSOR_BIN   the versor binary (default target/release/versor; CI passes its static build)
#   PYTHON       the interpreter that creates the venvs (default python3)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
PYTHON=${PYTHON:-python3}
VERSOR_BIN=${VERSOR_BIN:-$ROOT/target/release/versor}
case "$VERSOR_BIN" in /*) ;; *) VERSOR_BIN=$ROOT/$VERSOR_BIN ;; esac
if [ ! -x "$VERSOR_BIN" ]; then
    echo "no versor binary at $VERSOR_BIN: cargo build --release --locked --bin versor" >&2
    exit 1
fi
export VERSOR_BIN
PKG=$ROOT/clients/python
WORK=$(mktemp -d -t versor-pyclient.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
PIP=(--quiet --disable-pip-version-check)
step() { printf '\n== [%s s] %s\n' "$SECONDS" "$*"; }
SECONDS=0

step "wheel: a fresh build venv (hatchling), pip wheel --no-build-isolation"
"$PYTHON" -m venv "$WORK/build"
"$WORK/build/bin/pip" install "${PIP[@]}" --no-compile -r "$PKG/requirements-build.txt"
"$WORK/build/bin/pip" wheel "${PIP[@]}" --no-deps --no-build-isolation -w "$WORK/dist" "$PKG"
WHEEL=$(ls "$WORK"/dist/versor_client-*.whl)
"$WORK/build/bin/python" - "$WHEEL" <<'PY'
import sys, zipfile
names = set(zipfile.ZipFile(sys.argv[1]).namelist())
need = {"versor/__init__.py", "versor/_ops.py", "versor/py.typed"}
assert need <= names, f"the wheel lacks {sorted(need - names)}"
assert not any(n.startswith(("suite/", "versor/suite", "tests/")) or "test_grpc" in n for n in names), names
meta = next(n for n in names if n.endswith(".dist-info/METADATA"))
requires = [line.split(":", 1)[1].strip() for line in
            zipfile.ZipFile(sys.argv[1]).read(meta).decode().splitlines()
            if line.startswith("Requires-Dist:")]
required = sorted(r.split(">")[0].split("=")[0].split("<")[0].strip() for r in requires
                  if "extra ==" not in r)
assert required == ["httpx", "numpy"], f"required dependencies: {required}"
print(f"{sys.argv[1].rsplit('/', 1)[1]}: {len(names)} files, requires {', '.join(required)}")
PY

step "a fresh test venv: the wheel and the pinned test dependencies"
"$PYTHON" -m venv "$WORK/test"
"$WORK/test/bin/pip" install "${PIP[@]}" --no-compile "$WHEEL" -r "$PKG/requirements-test.txt"

step "mypy --strict: the package, and the examples against the installed wheel"
(cd "$PKG" && "$WORK/test/bin/mypy" --strict --cache-dir "$WORK/mypy" src/versor)
(cd "$PKG/examples" && "$WORK/test/bin/mypy" --strict --cache-dir "$WORK/mypy" .)

step "pytest clients/python/suite against $VERSOR_BIN"
(cd "$PKG/suite" && "$WORK/test/bin/python" -m pytest -q)

step "versor-client checks passed"
