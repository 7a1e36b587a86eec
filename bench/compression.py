#!/usr/bin/env python3
"""What gzip costs a batch answer on loopback: 10^5 (or N) matrices -> quaternions, answered
as JSON and as .npy, by servers run with --batch-compression off / fastest / default, fetched
by curl (plain and --compressed) and by requests (its defaults, which ask for gzip, and with
Accept-Encoding: identity). p50 of 5 runs, end to end from the client, and the answer's bytes
on the wire.

    python bench/compression.py N URL_OFF URL_FASTEST URL_DEFAULT   (bench/compression.sh)
"""

import gzip
import io
import json
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import requests
from scipy.spatial.transform import Rotation

RUNS = 5
Q = "from=matrix&to=quaternion"


def p50(f):
    times = []
    for _ in range(RUNS):
        t0 = time.perf_counter()
        size = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), size


def main():
    n = int(float(sys.argv[1]))
    servers = dict(zip(["off", "fastest", "default"], sys.argv[2:5]))
    m = Rotation.random(n, random_state=3).as_matrix()
    json_body = json.dumps({"from": "matrix", "to": "quaternion", "data": m.ravel().tolist()})
    buf = io.BytesIO()
    np.save(buf, m)
    npy_body = buf.getvalue()
    files = {}
    for name, body in [("json", json_body.encode()), ("npy", npy_body)]:
        f = tempfile.NamedTemporaryFile(delete=False, suffix="." + name)
        f.write(body)
        f.close()
        files[name] = f.name
    session = requests.Session()
    ctypes = {"json": "application/json", "npy": "application/x-npy"}
    print(f"N = {n:,} matrices -> quaternions; request bodies: JSON {len(json_body):,} B, "
          f".npy {len(npy_body):,} B")
    print(f"{'server':9} {'body':5} {'client':28} {'p50 ms':>9} {'answer bytes':>13}")
    for policy, url in servers.items():
        for kind in ["json", "npy"]:
            target = f"{url}/v1/convert" + (f"?{Q}" if kind == "npy" else "")
            for client in ["curl", "curl --compressed", "requests defaults",
                           "requests identity"]:
                if client.startswith("curl"):
                    def run(client=client, target=target, kind=kind):
                        args = ["curl", "-sS", "-o", "/dev/null", "-w", "%{size_download}",
                                "-H", f"Content-Type: {ctypes[kind]}",
                                "--data-binary", "@" + files[kind], target]
                        if "compressed" in client:
                            args.insert(1, "--compressed")
                        return int(subprocess.run(args, capture_output=True, text=True,
                                                  check=True).stdout)
                else:
                    def run(client=client, target=target, kind=kind):
                        headers = {"Content-Type": ctypes[kind]}
                        if "identity" in client:
                            headers["Accept-Encoding"] = "identity"
                        body = json_body if kind == "json" else npy_body
                        r = session.post(target, data=body, headers=headers, stream=True)
                        raw = r.raw.read(decode_content=False)
                        wire = len(raw)
                        if r.headers.get("content-encoding") == "gzip":
                            raw = gzip.decompress(raw)
                        if kind == "json":
                            np.array(json.loads(raw)["data"])
                        else:
                            np.load(io.BytesIO(raw))
                        return wire
                t, size = p50(run)
                print(f"{policy:9} {kind:5} {client:28} {t * 1e3:9.1f} {size:13,}")


if __name__ == "__main__":
    main()
