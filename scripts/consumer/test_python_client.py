"""Runs the corpus through the Python client that openapi-python-client generated from the
served document (scripts/consumer/python-client.sh generates it into target/consumer/python).

Every operation must have a typed function whose 200 answer parses into its own model class
(not `Problem`, not `None`). Then, through those functions against the real server: all the
lecture's examples, and per operation one valid vector (compared by the corpus rule,
vectors/gen/rules.py) and one invalid vector (the typed `Problem` with the corpus's code). The
vectors chosen are the first whose input the generated request model round-trips exactly, so
nothing the client cannot express is sent. Prints "N passed, N failed".
"""

import glob
import importlib
import inspect
import json
import os
import sys
import typing

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "target", "consumer", "python"))
sys.path.insert(0, os.path.join(ROOT, "vectors", "gen"))
import rules  # noqa: E402
from versor_client import Client  # noqa: E402
from versor_client.models.problem import Problem  # noqa: E402

FAMILIES = ("algebra", "rotation", "conversion", "batch")


def operation(op):
    for family in FAMILIES:
        try:
            return importlib.import_module(f"versor_client.api.{family}.{op}")
        except ModuleNotFoundError:
            continue
    return None


def typed(module):
    """(request model class, 200 model class) from the annotations of `sync`."""
    hints = typing.get_type_hints(module.sync)
    body = hints["body"]
    ret = [t for t in typing.get_args(hints["return"]) if t not in (Problem, type(None))]
    return body, (ret[0] if len(ret) == 1 and inspect.isclass(ret[0]) else None)


def representable(model, value):
    try:
        return model.from_dict(value).to_dict() == value
    except (KeyError, TypeError, ValueError, AttributeError):
        return False


def main():
    url = os.environ["VERSOR_HTTP_URL"]
    client = Client(base_url=url, raise_on_unexpected_status=True)
    by_op, lecture = {}, []
    for path in sorted(glob.glob(os.path.join(ROOT, "vectors", "*.json"))):
        doc = json.load(open(path))
        for t in doc["tests"]:
            t = dict(t, op=t.get("op", doc.get("op")))
            (lecture if t["id"].startswith("lecture/") else by_op.setdefault(t["op"], [])).append(t)

    ops = sorted(set(by_op) | {t["op"] for t in lecture})
    passed, failed = 0, []
    typed_ops = 0
    models = {}
    for op in ops:
        module = operation(op)
        if module is None:
            failed.append(f"{op}: no generated function")
            continue
        body, ok = typed(module)
        if ok is None:
            failed.append(f"{op}: sync() has no typed 200 model")
            continue
        typed_ops += 1
        models[op] = (module, body, ok)
    print(f"{typed_ops}/{len(ops)} operations generated with typed responses")

    def run(t):
        module, body, ok = models[t["op"]]
        answer = module.sync(client=client, body=body.from_dict(t["input"]))
        if t["result"] == "valid":
            if not isinstance(answer, ok):
                return f"expected {ok.__name__}, got {answer!r}"
            return rules.check(t, answer.to_dict())
        if not isinstance(answer, Problem):
            return f"expected a Problem {t['error']}, got {answer!r}"
        return None if answer.code == t["error"] else f"code {answer.code!r}, expected {t['error']}"

    chosen = [t for t in lecture if t["op"] in models]
    for op, tests in sorted(by_op.items()):
        if op not in models:
            continue
        body = models[op][1]
        for result in ("valid", "invalid"):
            pick = next((t for t in tests if (t["result"] == "valid") == (result == "valid")
                         and representable(body, t["input"])), None)
            if pick is None:
                failed.append(f"{op}: no {result} vector the generated model can express")
            else:
                chosen.append(pick)
    for t in chosen:
        why = run(t)
        if why:
            failed.append(f"{t['id']}: {why}")
        else:
            passed += 1
    for f in failed:
        print(f"FAIL {f}")
    print(f"{len(chosen)} vectors ({len([t for t in chosen if t['id'].startswith('lecture/')])} "
          f"of them the lecture's) through the generated client")
    print(f"{passed} passed, {len(failed)} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
