"""Runs the README's gRPC snippets (the ```python block and the ```js block of its gRPC
section) against the real server and compares what they print with the output the README
shows in their comments: each `# ...` line after a Python statement, and the `// ...`
comment of the Node `console.log` line. The address 127.0.0.1:50051 is replaced by the test
server's. Usage: readme_snippets.py PYTHON_WITH_GRPCIO NODE_CLIENT_DIR STUB_DIR
"""

import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def block(text, lang, after):
    start = text.index(after)
    m = re.compile(r"```" + lang + r"\n(.*?)```", re.S).search(text, start)
    return m.group(1)


def main():
    python, node_dir, stubs = sys.argv[1:4]
    target = os.environ["VERSOR_GRPC_TARGET"]
    readme = open(os.path.join(ROOT, "README.md")).read()
    failures = 0

    py = block(readme, "python", "From Python").replace("127.0.0.1:50051", target)
    want = [line[2:] for line in py.splitlines() if line.startswith("# ")]
    got = subprocess.run([python, "-c", py], cwd=stubs, capture_output=True, text=True,
                         timeout=60)
    if got.stdout.splitlines() != want or got.returncode:
        failures += 1
        print(f"FAIL README Python snippet printed:\n{got.stdout}{got.stderr}expected:\n"
              + "\n".join(want))
    else:
        print(f"README Python snippet printed its {len(want)} lines exactly")

    js = block(readme, "js", "From Node").replace("127.0.0.1:50051", target)
    want = [m.group(1) for m in re.finditer(r"console\.log\(.*?\);\s*// (.*)", js)]
    path = os.path.join(node_dir, "readme-snippet.mjs")
    with open(path, "w") as f:
        f.write(js)
    try:
        got = subprocess.run(["node", path], cwd=node_dir, capture_output=True, text=True,
                             timeout=60)
    finally:
        os.remove(path)
    if got.stdout.splitlines() != want or got.returncode:
        failures += 1
        print(f"FAIL README Node snippet printed:\n{got.stdout}{got.stderr}expected:\n"
              + "\n".join(want))
    else:
        print(f"README Node snippet printed its {len(want)} line exactly")
    print(f"{2 - failures} passed, {failures} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
