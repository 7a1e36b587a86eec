"""Runs the README's gRPC snippets against the real server, as a reader would, and compares
what they print with the output the README shows in their comments:
- Python: the ```sh block of the section (a venv, grpcio-tools stubs into `stubs/`, the run)
  executed as written in a fresh folder outside the clone, with `VERSOR` set to the clone and
  the ```python block that follows saved there as quickstart.py; each `# ...` line after a
  Python statement is what the last command must print.
- Node: the ```js block, run from clients/node; the `// ...` comment of its `console.log` line.
The address 127.0.0.1:50051 is replaced by the test server's.
Usage: readme_snippets.py NODE_CLIENT_DIR
"""

import os
import re
import shlex
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def block(text, lang, after):
    start = text.index(after)
    m = re.compile(r"```" + lang + r"\n(.*?)```", re.S).search(text, start)
    return m.group(1)


def main():
    node_dir = sys.argv[1]
    target = os.environ["VERSOR_GRPC_TARGET"]
    readme = open(os.path.join(ROOT, "README.md")).read()
    failures = 0

    shell = block(readme, "sh", "From Python")
    # One command per entry: a line ending in a backslash continues on the next.
    commands = [c.strip() for c in shell.replace("\\\n", " ").splitlines() if c.strip()]
    py = block(readme, "python", "From Python").replace("127.0.0.1:50051", target)
    want = [line[2:] for line in py.splitlines() if line.startswith("# ")]
    env = dict(os.environ, VERSOR=ROOT)
    with tempfile.TemporaryDirectory(prefix="versor-readme-") as folder:
        with open(os.path.join(folder, "quickstart.py"), "w") as f:
            f.write(py)
        setup = subprocess.run(["bash", "-euo", "pipefail", "-c", "\n".join(commands[:-1])],
                               cwd=folder, env=env, capture_output=True, text=True, timeout=600)
        got = subprocess.run(["bash", "-euo", "pipefail", "-c", commands[-1]], cwd=folder,
                             env=env, capture_output=True, text=True, timeout=60)
    if setup.returncode:
        failures += 1
        print(f"FAIL README Python set-up ({shlex.join(commands[:-1])}):\n{setup.stdout}"
              f"{setup.stderr}")
    elif got.stdout.splitlines() != want or got.returncode:
        failures += 1
        print(f"FAIL README Python snippet printed:\n{got.stdout}{got.stderr}expected:\n"
              + "\n".join(want))
    else:
        print(f"README Python quick start ran from a folder outside the clone and printed its "
              f"{len(want)} lines exactly")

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
