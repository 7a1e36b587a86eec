#!/usr/bin/env python3
"""What compressing a batch answer costs end to end on loopback: N matrices -> quaternions,
answered as JSON and as .npy, by servers run with --batch-compression off / fastest (gzip,
zstd or brotli as the client asks) / zstd / br. The client is requests, asking for one
encoding (identity, gzip, zstd, br) or sending its own default Accept-Encoding; the time is
post to decoded numpy array (decompression and parsing included), p50 of RUNS runs, and the
ratio to identity of the same body type in the same run.

    python bench/compression.py URL_OFF URL_FASTEST URL_ZSTD URL_BR N [N ...]
"""

import gzip
import io
import json
import os
import statistics
import sys
import time

import brotli
import numpy as np
import requests
import zstandard
from scipy.spatial.transform import Rotation

RUNS = int(os.environ.get("RUNS", "5"))
Q = "from=matrix&to=quaternion"
DECODE = {
    None: lambda b: b,
    "gzip": gzip.decompress,
    "zstd": lambda b: zstandard.ZstdDecompressor().decompressobj().decompress(b),
    "br": brotli.decompress,
}


def p50(f):
    times, size = [], None
    for _ in range(RUNS):
        t0 = time.perf_counter()
        size = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), size


def main():
    off, fastest, zstd_url, br_url = sys.argv[1:5]
    sizes = [int(float(a)) for a in sys.argv[5:]] or [10**5]
    session = requests.Session()
    default_ae = session.headers["Accept-Encoding"]
    print(f"requests {requests.__version__} default Accept-Encoding: {default_ae!r}; "
          f"p50 of {RUNS}; load: {os.getloadavg()[0]:.2f}")
    # (label, server, Accept-Encoding or None for requests' default)
    clients = [
        ("identity", off, "identity"),
        ("gzip fastest", fastest, "gzip"),
        ("zstd fastest", zstd_url, "zstd"),
        ("br fastest", br_url, "br"),
        ("defaults, server off", off, None),
        ("defaults, server fastest", fastest, None),
        ("defaults, server zstd", zstd_url, None),
    ]
    print(f"{'N':>9} {'body':5} {'client':26} {'p50 ms':>9} {'x identity':>10} "
          f"{'answer bytes':>13} {'encoding':>8}")
    for n in sizes:
        m = Rotation.random(n, random_state=3).as_matrix()
        buf = io.BytesIO()
        np.save(buf, m)
        bodies = {
            "json": json.dumps({"from": "matrix", "to": "quaternion",
                                "data": m.ravel().tolist()}).encode(),
            "npy": buf.getvalue(),
        }
        ctypes = {"json": "application/json", "npy": "application/x-npy"}
        for kind in ["json", "npy"]:
            base = None
            for label, url, ae in clients:
                target = f"{url}/v1/convert" + (f"?{Q}" if kind == "npy" else "")
                seen = {}

                def run(target=target, kind=kind, ae=ae, seen=seen):
                    headers = {"Content-Type": ctypes[kind]}
                    if ae is not None:
                        headers["Accept-Encoding"] = ae
                    r = session.post(target, data=bodies[kind], headers=headers, stream=True)
                    r.raise_for_status()
                    raw = r.raw.read(decode_content=False)
                    enc = r.headers.get("content-encoding")
                    seen["enc"] = enc or "-"
                    data = DECODE[enc](raw)
                    if kind == "json":
                        q = np.array(json.loads(data)["data"])
                    else:
                        q = np.load(io.BytesIO(data))
                    assert q.size == 4 * n, q.shape
                    return len(raw)

                t, size = p50(run)
                base = base or t
                print(f"{n:>9,} {kind:5} {label:26} {t * 1e3:9.1f} {t / base:10.2f} "
                      f"{size:13,} {seen['enc']:>8}", flush=True)


if __name__ == "__main__":
    main()
