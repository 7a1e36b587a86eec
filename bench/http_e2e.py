#!/usr/bin/env python3
"""End to end: N random rotation matrices converted to quaternions by POST /v1/convert over
HTTP JSON (the body built and sent by this client, parsed, converted and answered by the
server), beside scipy converting the same matrices in-process. Prints `e2e <name> <N> <rot/s>`.

    python bench/http_e2e.py URL [N]
"""

import json
import sys
import time
import urllib.request

from scipy.spatial.transform import Rotation as R


def main():
    url = sys.argv[1].rstrip("/")
    n = int(float(sys.argv[2])) if len(sys.argv) > 2 else 1000000
    m = R.random(n, random_state=7).as_matrix()
    t0 = time.perf_counter()
    body = json.dumps({"from": "matrix", "to": "quaternion", "data": m.ravel().tolist()}).encode()
    t_encode = time.perf_counter() - t0
    best = float("inf")
    for _ in range(3):
        req = urllib.request.Request(url + "/v1/convert", data=body,
                                     headers={"Content-Type": "application/json"})
        t0 = time.perf_counter()
        with urllib.request.urlopen(req, timeout=120) as resp:
            raw = resp.read()
        best = min(best, time.perf_counter() - t0)
    out = json.loads(raw)["data"]
    assert len(out) == 4 * n
    print(f"# request body {len(body) / 1e6:.0f} MB (client JSON encoding {t_encode:.2f} s, not "
          f"counted), response {len(raw) / 1e6:.0f} MB", flush=True)
    print(f"e2e http_convert_matrix_to_quaternion {n} {n / best:.0f}", flush=True)
    t = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        R.from_matrix(m).as_quat()
        t = min(t, time.perf_counter() - t0)
    print(f"e2e scipy_in_process_matrix_to_quaternion {n} {n / t:.0f}", flush=True)


if __name__ == "__main__":
    main()
