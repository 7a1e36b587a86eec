#!/usr/bin/env python3
"""Writes src/versor/_ops.py, the client's method per operation, from `versor ops --json`.

    python gen.py [--ops ops.json | --bin target/release/versor] [--check]

The operation table of the server (`versor ops --json`, the registry every door and openapi.yaml
come from) says each operation's request and response fields, their kinds, and, for batch
operations, the arrays of their binary bodies and the width of one item. This script turns it
into one method per operation for `versor.Client` and one for `versor.AsyncClient`, and a
result dataclass where an answer has more than one field. `--check` fails (exit 1) when the
committed file differs from what it would write (suite/test_generated.py runs it).
Standard library only.
"""

from __future__ import annotations

import argparse
import json
import keyword
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
OUT = HERE / "src" / "versor" / "_ops.py"
REPO = HERE.parents[1]

# kind -> (parameter type, encoder format), for the JSON body of single operations
PARAM = {
    "quaternion": ("QuatLike", "_w.enc_quat({v}, scalar_first)"),
    "list<quaternion>": ("QuatsLike", "_w.enc_quats({v}, scalar_first)"),
    "vector3": ("VecLike", "_w.enc_vec({v})"),
    "list<vector3>": ("VecsLike", "_w.enc_vecs({v})"),
    "matrix3": ("MatLike", "_w.enc_mat({v})"),
    "number": ("float", "_w.num({v})"),
    "list<number>": ("NumsLike", "_w.nums({v})"),
    "bool": ("bool", "bool({v})"),
    "integer": ("int", "int({v})"),
    "u64": ("int", "int({v})"),
    "string": ("str", "str({v})"),
    "euler_sequence": ("str", "str({v})"),
    "frame": ('Literal["body", "world"]', "str({v})"),
    "representation": ("Representation", "str({v})"),
}
# kind -> (return type, decoder format) of a JSON answer's field
RESULT = {
    "quaternion": ("Array", "_w.dec_quat({v}, scalar_first)"),
    "list<quaternion>": ("Array", "_w.dec_quats({v}, scalar_first)"),
    "vector3": ("Array", "_w.dec_vec({v})"),
    "list<vector3>": ("Array", "_w.dec_vecs({v})"),
    "matrix3": ("Array", "_w.dec_mat({v})"),
    "number": ("float", "float({v})"),
    "list<number>": ("Array", "_w.dec_nums({v})"),
    "bool": ("bool", "bool({v})"),
    "list<string>": ("list[str]", "[str(s) for s in {v}]"),
}
# kind -> type of a binary answer's array
ARRAY_RESULT = {
    "list<number>": "Array",
    "quaternion": "Array",
    "list<bool>": "npt.NDArray[np.bool_]",
    "list<integer>": "npt.NDArray[np.int64]",
    "list<string>": "list[str]",
}


def py(name: str) -> str:
    return name + "_" if keyword.iskeyword(name) else name


def pascal(name: str) -> str:
    return "".join(p.capitalize() for p in name.split("_"))


def width(w: object) -> str:
    if isinstance(w, dict):
        if "of" in w:
            return repr(w["of"])
        return repr(f"single{w['single']}")
    return repr(w)


def has_order(op: dict) -> bool:
    kinds = {f["kind"] for f in op["request"] + op["response"]}
    return bool(kinds & {"quaternion", "list<quaternion>", "layout"})


def spec_line(op: dict) -> str:
    req = [a for a in op["arrays"] if a["request"] is not None]
    ans = [a for a in op["arrays"] if a["answer"] is not None]
    fields = tuple(f["name"] for f in op["request"])
    ra = ", ".join(f"ArraySpec({a['field']!r}, {width(a['request'])})" for a in req)
    aa = ", ".join(f"ArraySpec({a['field']!r}, {width(a['answer'])})" for a in ans)
    return (f"    {op['name']!r}: OpSpec({op['name']!r}, {op['http']['path']!r}, "
            f"{op['output']!r}, {fields!r},\n"
            f"        ({ra}{',' if len(req) == 1 else ''}),\n"
            f"        ({aa}{',' if len(ans) == 1 else ''})),")


def result_class(op: dict, types: list[tuple[str, str]]) -> list[str]:
    name = pascal(op["name"]) + "Result"
    lines = ["", "", "@dataclass(frozen=True)", f"class {name}:",
             f'    """The answer of `{op["name"]}`: {op["summary"]}."""', ""]
    lines += [f"    {py(f)}: {t}" for f, t in types]
    return lines


def method(op: dict, is_async: bool, results: list[str]) -> list[str]:
    binary = bool(op["arrays"])
    name = op["name"]
    req_arrays = {a["field"] for a in op["arrays"] if a["request"] is not None}
    ans_arrays = [a["field"] for a in op["arrays"] if a["answer"] is not None]
    order = has_order(op)
    params: list[str] = []
    fields = [f for f in op["request"] if f["kind"] != "layout"]
    fields.sort(key=lambda f: not f["required"])
    for f in fields:
        if f["name"] in req_arrays:
            t = "ArrayLike"
        else:
            t = PARAM[f["kind"]][0]
        params.append(f"{py(f['name'])}: {t}" if f["required"] else
                      f"{py(f['name'])}: {t} | None = None")
    if order:
        params.append("scalar_first: bool = True")
    resp = {f["name"]: f for f in op["response"]}
    out_fields = ans_arrays if binary else [f["name"] for f in op["response"]]
    types: list[tuple[str, str]] = []
    for fname in out_fields:
        f = resp[fname]
        t = ARRAY_RESULT[f["kind"]] if binary else RESULT[f["kind"]][0]
        if not binary and not f["required"] and f["kind"] != "list<string>":
            t += " | None"
        types.append((fname, t))
    single = len(types) == 1
    rtype = types[0][1] if single else pascal(name) + "Result"
    if not single and not is_async:
        results.extend(result_class(op, types))
    aw = "await " if is_async else ""
    d = "async def" if is_async else "def"
    sig = ", ".join(["self", "*"] + params)
    lines = ["", f"    {d} {name}({sig}) -> {rtype}:"]
    doc = f"{op['summary']} (`POST {op['http']['path']}`)."
    if binary:
        doc += "\n\n        Arrays in, arrays out, as `.npy` / `.npz`, chunked under the server's limits."
    if order:
        doc += ("\n\n        `scalar_first`: quaternions as w, x, y, z (True, versor's order) or "
                "x, y, z, w.")
    lines.append(f'        """{doc}\n        """')
    if binary:
        arrays = ", ".join(f"{f['name']!r}: {py(f['name'])}" for f in op["request"]
                           if f["name"] in req_arrays)
        others = ", ".join(f"{f['name']!r}: {py(f['name'])}" for f in fields
                           if f["name"] not in req_arrays)
        lines.append(f"        r = {aw}self._batch(OPS[{name!r}], {{{arrays}}}, {{{others}}}, "
                     f"{'scalar_first' if order else 'True'})")
        vals = [f"r[{f!r}]" for f, _ in types]
    else:
        lines.append("        body: dict[str, Any] = {}")
        for f in fields:
            enc = PARAM[f["kind"]][1].format(v=py(f["name"]))
            if f["required"]:
                lines.append(f"        body[{f['name']!r}] = {enc}")
            else:
                lines.append(f"        if {py(f['name'])} is not None:")
                lines.append(f"            body[{f['name']!r}] = {enc}")
        lines.append(f"        r = {aw}self._json({name!r}, body)")
        vals = []
        for fname, _ in types:
            f = resp[fname]
            dec = RESULT[f["kind"]][1]
            if f["required"]:
                vals.append(dec.format(v=f"r[{fname!r}]"))
            elif f["kind"] == "list<string>":
                vals.append(dec.format(v=f"r.get({fname!r}, [])"))
            else:
                vals.append(f"(None if r.get({fname!r}) is None else "
                            f"{dec.format(v=f'r[{fname!r}]')})")
    if single:
        ret = vals[0]
        if binary:
            ret = f"{ret}  # type: ignore[no-any-return]"
            lines.append(f"        return {ret}")
        else:
            lines.append(f"        return {ret}")
    else:
        args = ", ".join(f"{py(f)}={v}" for (f, _), v in zip(types, vals))
        lines.append(f"        return {pascal(name)}Result({args})")
    return lines


def generate(doc: dict) -> str:
    ops = doc["operations"]
    reprs = sorted({"quaternion", "matrix", "axis_angle", "rotation_vector", "euler", "mrp"})
    head = [
        "# Generated by clients/python/gen.py from `versor ops --json`; do not edit.",
        "# Regenerate: python clients/python/gen.py --bin target/release/versor",
        '"""One method per versor operation, for `Client` (blocking) and `AsyncClient`."""',
        "",
        "from __future__ import annotations",
        "",
        "from dataclasses import dataclass",
        "from typing import Any, Literal",
        "",
        "import numpy as np",
        "import numpy.typing as npt",
        "",
        "from . import _wire as _w",
        "from ._base import ArraySpec, OpSpec, _AsyncBase, _SyncBase",
        "from ._wire import Array, ArrayLike, MatLike, NumsLike, QuatLike, QuatsLike, VecLike, VecsLike",
        "",
        "Representation = Literal[" + ", ".join(repr(r) for r in reprs) + "]",
        "",
        "#: Every operation of the server this client was generated from, by name.",
        "OPS: dict[str, OpSpec] = {",
    ]
    head += [spec_line(op) for op in ops]
    head += ["}"]
    results: list[str] = []
    sync = ["", "", "class _SyncOps(_SyncBase):",
            '    """The operations, blocking (generated)."""']
    asyn = ["", "", "class _AsyncOps(_AsyncBase):",
            '    """The operations, awaiting (generated)."""']
    for op in ops:
        sync += method(op, False, results)
        asyn += method(op, True, [])
    names = [line[len("class "):-1] for line in results if line.startswith("class ")]
    allx = ["", "", "__all__ = ["] + [f"    {n!r}," for n in ["OPS", "Representation"] + names] + ["]"]
    return "\n".join(head + results + sync + asyn + allx) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ops", help="a file of `versor ops --json` (default: run --bin)")
    ap.add_argument("--bin", default=os.environ.get("VERSOR_BIN", str(REPO / "target/release/versor")))
    ap.add_argument("--check", action="store_true", help="fail if the committed file differs")
    a = ap.parse_args()
    if a.ops:
        doc = json.loads(Path(a.ops).read_text())
    else:
        doc = json.loads(subprocess.run([a.bin, "ops", "--json"], check=True,
                                        capture_output=True, text=True).stdout)
    text = generate(doc)
    if a.check:
        if not OUT.exists() or OUT.read_text() != text:
            print(f"{OUT} differs from what gen.py writes: run python {__file__}", file=sys.stderr)
            sys.exit(1)
        return
    OUT.write_text(text)
    print(f"wrote {OUT} ({len(doc['operations'])} operations)")


if __name__ == "__main__":
    main()
