import json
import sys


def conjugate(w, x, y, z):  # stands in for your library's function
    return w, -x, -y, -z


def number(v):  # the corpus spells non-finite numbers as strings
    return float(v) if not isinstance(v, str) else float(v.replace("Infinity", "inf"))


for line in sys.stdin:
    req = json.loads(line)
    op, inp = req["op"], req["input"]
    try:
        if op == "about":
            answer = {"library": "example", "version": "1", "language": "python", "adapter": "0.1"}
        elif op == "conjugate":
            w, x, y, z = conjugate(*(number(inp["q"][k]) for k in "wxyz"))
            answer = {"quaternion": {"w": w, "x": x, "y": y, "z": z}}
        else:
            answer = {"unsupported": True, "reason": f"no {op} in this library"}
        text = json.dumps(answer, allow_nan=False)
    except Exception as e:  # the library raised: say so, never invent a result
        text = json.dumps({"error": "raised", "detail": repr(e)})
    print(text, flush=True)
