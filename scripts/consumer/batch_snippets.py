"""Runs every ```python block of docs/batch.md against the real server, as a numpy user would
copy it, and compares what it prints with the output the page shows: the `# ...` lines of the
block, in order. The page's addresses (127.0.0.1:8080 for HTTP, 127.0.0.1:50051 for gRPC) are
replaced by the test server's. Usage: batch_snippets.py PYTHON STUB_DIR
"""

import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    python, stubs = sys.argv[1:3]
    http = os.environ["VERSOR_HTTP_URL"]
    grpc_target = os.environ["VERSOR_GRPC_TARGET"]
    page = open(os.path.join(ROOT, "docs", "batch.md")).read()
    blocks = re.findall(r"```python\n(.*?)```", page, re.S)
    if not blocks:
        print("FAIL docs/batch.md has no python block")
        sys.exit(1)
    failures = 0
    for i, code in enumerate(blocks, 1):
        code = code.replace("http://127.0.0.1:8080", http).replace("127.0.0.1:50051", grpc_target)
        want = [line[2:] for line in code.splitlines() if line.startswith("# ")]
        got = subprocess.run([python, "-c", code], cwd=stubs, capture_output=True, text=True,
                             timeout=120)
        if got.returncode or got.stdout.splitlines() != want:
            failures += 1
            print(f"FAIL docs/batch.md python block {i} printed:\n{got.stdout}{got.stderr}"
                  "expected:\n" + "\n".join(want))
        else:
            print(f"docs/batch.md python block {i} printed its {len(want)} lines exactly")
    print(f"{len(blocks) - failures} passed, {failures} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
