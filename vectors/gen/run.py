#!/usr/bin/env python3
"""Example runner: send every vector to a running versor and compare by its rule.

    python vectors/gen/run.py --url http://127.0.0.1:8080 [--only OP] [--files vectors/add.json]

For each test: POST its `input` to {url}/v1/{op}. A valid test must answer 200 with a body that
passes rules.check; an invalid test must answer 4xx application/problem+json whose `code` is the
test's `error`. Every failure names the test id. Standard library only (+ rules.py).
"""

import argparse
import glob
import json
import os
import sys
import urllib.error
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import rules  # noqa: E402


def post(url, body):
    req = urllib.request.Request(url, data=json.dumps(body).encode(), method="POST",
                                 headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read() or b"null")
    except urllib.error.HTTPError as e:
        raw = e.read()
        try:
            return e.code, json.loads(raw)
        except ValueError:
            return e.code, raw.decode(errors="replace")


def run_test(base, op, t):
    status, got = post(f"{base}/v1/{op}", t["input"])
    if t["result"] == "valid":
        if status != 200:
            return f"HTTP {status}: {got}"
        return rules.check(t, got)
    if not 400 <= status < 500:
        return f"expected an error {t['error']}, got HTTP {status}: {got}"
    code = got.get("code") if isinstance(got, dict) else None
    return None if code == t["error"] else f"expected error {t['error']}, got {code!r}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    ap.add_argument("--only", help="run one op")
    ap.add_argument("--files", nargs="*")
    a = ap.parse_args()
    files = a.files or sorted(glob.glob(os.path.join(os.path.dirname(HERE), "*.json")))
    fails = n = 0
    for path in files:
        doc = json.load(open(path))
        for t in doc["tests"]:
            op = t.get("op", doc["op"])
            if a.only and op != a.only:
                continue
            n += 1
            why = run_test(a.url.rstrip("/"), op, t)
            if why:
                fails += 1
                print(f"FAIL {t['id']}: {why}")
    print(f"{n - fails}/{n} passed")
    sys.exit(1 if fails else 0)


if __name__ == "__main__":
    main()
