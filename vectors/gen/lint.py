#!/usr/bin/env python3
"""Lint the versor corpus: python vectors/gen/lint.py [files...]

Checks every vectors/*.json: valid against vectors/schema/versor-vectors-v2.schema.json (JSON
Schema 2020-12); canonical formatting (byte-equal to the generator's rendering); ids unique across
the corpus, prefixed by the op (lecture.json: "lecture/"); numberOfTests right; every flag defined
in notes and every note used; input a well-formed request of its op for valid tests; expected of
the op's response shape; rule and error names known; no absolute tolerance above 4 eps (8u)
times the answer's size (rules.lint_hit) unless the comment says why ("tolerance: ..."). Exit 1
on any problem, naming the test id.
"""

import glob
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from jsonschema import Draft202012Validator  # noqa: E402

import rules  # noqa: E402
from mpq import Refused  # noqa: E402
from wire import OPS, parse  # noqa: E402

VECTORS = os.path.dirname(HERE)
SCHEMA = os.path.join(VECTORS, "schema", "versor-vectors-v2.schema.json")


def shape_ok(t, v):
    num = lambda x: isinstance(x, (int, float)) and not isinstance(x, bool)  # noqa: E731
    if t == "num":
        return num(v)
    if t == "bool":
        return isinstance(v, bool)
    if t == "Q":
        return isinstance(v, dict) and set(v) == set("wxyz") and all(num(v[k]) for k in v)
    if t == "V":
        return isinstance(v, list) and len(v) == 3 and all(num(c) for c in v)
    if t == "M":
        return isinstance(v, list) and len(v) == 3 and all(shape_ok("V", r) for r in v)
    if t == "listQ":
        return isinstance(v, list) and all(shape_ok("Q", q) for q in v)
    if t == "listV":
        return isinstance(v, list) and all(shape_ok("V", x) for x in v)
    if t == "listnum":
        return isinstance(v, list) and all(num(c) for c in v)
    if t == "listint":
        return isinstance(v, list) and v and all(isinstance(c, int) and not isinstance(c, bool)
                                                 and c >= 0 for c in v)
    if t == "listbool":
        return isinstance(v, list) and all(isinstance(c, bool) for c in v)
    if t == "liststr":
        return isinstance(v, list) and v and all(isinstance(s, str) for s in v)
    return False


def check_expected(op, rule, exp):
    if rule == "haar_statistics":
        return set(exp) == {"count", "unit_tol", "mean_outer"} and op == "random"
    spec = OPS[op][4]
    need = {k for k in spec if not k.endswith("?")}
    allowed = {k.rstrip("?") for k in spec}
    if not need <= set(exp) <= allowed:
        return False
    return all(shape_ok(spec.get(k, spec.get(k + "?")), v) for k, v in exp.items())


def lint(paths):
    import generate  # the canonical renderer
    schema = json.load(open(SCHEMA))
    Draft202012Validator.check_schema(schema)
    validator = Draft202012Validator(schema)
    problems = []
    seen = {}
    total = 0
    for path in paths:
        name = os.path.basename(path)
        text = open(path).read()
        try:
            doc = json.loads(text)
        except ValueError as e:
            problems.append(f"{name}: not JSON: {e}")
            continue
        for err in validator.iter_errors(doc):
            loc = "/".join(str(p) for p in err.absolute_path)
            problems.append(f"{name}: schema: {loc}: {err.message[:200]}")
        if generate.render(doc) != text:
            problems.append(f"{name}: not in canonical format (run vectors/gen/generate.py)")
        tests = doc.get("tests", [])
        total += len(tests)
        if doc.get("numberOfTests") != len(tests):
            problems.append(f"{name}: numberOfTests {doc.get('numberOfTests')} != {len(tests)}")
        op_file = doc.get("op")
        if op_file != "mixed" and name != f"{op_file}.json":
            problems.append(f"{name}: op {op_file!r} does not match the file name")
        notes = doc.get("notes", {})
        used = set()
        for t in tests:
            tid = t.get("id", "?")
            if tid in seen:
                problems.append(f"{tid}: duplicate id (also in {seen[tid]})")
            seen[tid] = name
            op = t.get("op", op_file)
            prefix = "lecture" if op_file == "mixed" else op_file
            if not tid.startswith(prefix + "/"):
                problems.append(f"{tid}: id must start with {prefix}/")
            if op not in OPS:
                problems.append(f"{tid}: unknown op {op!r}")
                continue
            for f in t.get("flags", []):
                used.add(f)
                if f not in notes:
                    problems.append(f"{tid}: flag {f} not defined in notes")
            if (t.get("source") == "lecture") != (op_file == "mixed"):
                problems.append(f"{tid}: source 'lecture' belongs to lecture.json only")
            if t.get("result") == "valid":
                try:
                    parse(op, t["input"])
                except Refused as e:
                    problems.append(f"{tid}: valid test whose input is refused: {e}")
                if t.get("rule") not in rules.RULES:
                    problems.append(f"{tid}: unknown rule {t.get('rule')!r}")
                elif not check_expected(op, t["rule"], t.get("expected", {})):
                    problems.append(f"{tid}: expected is not a {op} response body")
                elif (rules.lint_hit(t["rule"], t.get("tol", 0.0), t.get("expected"),
                                     t["input"]) and rules.TOL_MARK not in t.get("comment", "")):
                    size = rules.answer_size(t.get("expected"), t["input"])
                    problems.append(f"{tid}: absolute tolerance {t.get('tol')} is more than 4 eps "
                                    f"(8u) times the answer's size {size:.3g}, and the comment "
                                    f"does not say why ('{rules.TOL_MARK} ...')")
                if "GimbalThreshold" in t.get("flags", []) and t.get("rule") != "euler":
                    problems.append(f"{tid}: GimbalThreshold outside rule euler")
                if t.get("scipy", {}).get("status") == "differ" and not any(
                        f.startswith("Scipy") for f in t.get("flags", [])):
                    problems.append(f"{tid}: scipy differs without a Scipy* flag")
            elif t.get("result") == "invalid":
                if t.get("error") == "malformed_request":
                    continue
                try:
                    parse(op, t["input"])
                except Refused as e:
                    if e.code != t["error"]:
                        problems.append(f"{tid}: input fails as {e.code}, not {t['error']}")
        for f in set(notes) - used:
            problems.append(f"{name}: note {f} is not used by any test")
    if len(paths) > 1:  # the whole corpus: the release rules (vectors/CHANGELOG.md)
        import releases
        all_tests = [t for p in paths for t in json.load(open(p)).get("tests", [])]
        problems += releases.check(all_tests)
        versions = {json.load(open(p)).get("version") for p in paths}
        if versions != {releases.version()}:
            problems.append(f"versions {sorted(map(str, versions))} in the files, "
                            f"{releases.version()} in CHANGELOG.md")
    for p in problems:
        print(p)
    print(f"lint: {len(paths)} files, {total} tests, {len(problems)} problems")
    return 1 if problems else 0


def main():
    paths = sys.argv[1:] or sorted(glob.glob(os.path.join(VECTORS, "*.json")))
    sys.exit(lint(paths))


if __name__ == "__main__":
    main()
