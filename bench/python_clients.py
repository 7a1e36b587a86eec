#!/usr/bin/env python3
"""N random rotation matrices -> quaternions from Python, through every path a numpy user has
to versor, beside scipy in-process in the same run.

    python bench/python_clients.py HTTP_URL GRPC_TARGET STUB_DIR [N ...]

(bench/python_clients.sh starts the server, builds the venv and the stubs, and calls this.)
Each path is timed end to end from the client's side: encoding the request from a numpy array,
the call, and decoding the answer into a numpy array of shape (N, 4), scalar last as scipy
gives it. Every answer is checked against scipy to 1e-12 (up to sign) before it is timed.
Prints the p50 of 5 runs per path, rotations per second and the ratio to scipy (above 1: faster
than scipy in-process), and the load average before and after.
"""

import io
import json
import os
import statistics
import sys
import time

import grpc
import numpy as np
import requests
from scipy.spatial.transform import Rotation

RUNS = 5
OPTIONS = {"from": "matrix", "to": "quaternion", "to_layout": "xyzw"}
# A channel that takes the answers of a large batch: grpcio refuses messages over 4 MiB by
# default (1.3e5 quaternions as doubles).
CHANNEL_OPTIONS = [
    ("grpc.max_receive_message_length", 512 * 1024 * 1024),
    ("grpc.max_send_message_length", 512 * 1024 * 1024),
]
STREAM_CHUNK = 65_536


def same_up_to_sign(got, want):
    got = np.asarray(got).reshape(want.shape)
    sign = np.where(np.sum(got * want, axis=1) < 0, -1.0, 1.0)[:, None]
    return float(np.max(np.abs(got * sign - want))) if len(want) else 0.0


class NpyBody:
    """The bytes `np.save` writes, without copying the array: its header, then its own memory
    (as docs/batch.md shows). requests sends it with a Content-Length, in one `sendall` each."""

    def __init__(self, a):
        a = np.ascontiguousarray(a, "<f8")
        head = io.BytesIO()
        np.lib.format.write_array_header_1_0(head, np.lib.format.header_data_from_array_1_0(a))
        self.parts = [head.getvalue(), memoryview(a).cast("B")]

    def __len__(self):
        return sum(len(p) for p in self.parts)

    def __iter__(self):
        return iter(self.parts)


def paths(http, pb, stub):
    session = requests.Session()

    def http_json(m):
        # requests' defaults: Accept-Encoding: gzip, deflate; the body through json.dumps.
        body = dict(OPTIONS, data=m.ravel().tolist())
        r = session.post(f"{http}/v1/convert", json=body)
        r.raise_for_status()
        return np.array(r.json()["data"]).reshape(-1, 4)

    def http_npy(m):
        # The plain idiom: np.save to a buffer, np.load of the answer's bytes (four copies of
        # the numbers in the client, each into fresh memory).
        buf = io.BytesIO()
        np.save(buf, m)
        r = session.post(f"{http}/v1/convert", params=OPTIONS, data=buf.getvalue(),
                         headers={"Content-Type": "application/x-npy"})
        r.raise_for_status()
        return np.load(io.BytesIO(r.content))

    def http_npy_copy_free(m):
        # The array's own memory out; the answer read from the socket straight into its array.
        r = session.post(f"{http}/v1/convert", params=OPTIONS, data=NpyBody(m),
                         headers={"Content-Type": "application/x-npy"}, stream=True)
        r.raise_for_status()
        return np.lib.format.read_array(r.raw)

    def http_raw(m):
        r = session.post(f"{http}/v1/convert", params=OPTIONS,
                         data=memoryview(np.ascontiguousarray(m, "<f8")).cast("B"),
                         headers={"Content-Type": "application/octet-stream"}, stream=True)
        r.raise_for_status()
        return np.frombuffer(r.raw.read(), "<f8").reshape(-1, 4)

    def request(**arrays):
        return pb.ConvertRequest(**{"from": pb.REPRESENTATION_MATRIX},
                                 to=pb.REPRESENTATION_QUATERNION, to_layout=pb.LAYOUT_XYZW,
                                 **arrays)

    def grpc_packed(m):
        return np.array(stub.Convert(request(data=m.ravel().tolist())).data).reshape(-1, 4)

    def grpc_bytes(m):
        answer = stub.Convert(request(data_le=m.astype("<f8").tobytes()))
        return np.frombuffer(answer.data_le, "<f8").reshape(-1, 4)

    def convert_stream(m):
        flat = m.reshape(-1, 9)
        chunks = (pb.ConvertStreamRequest(chunk=request(data_le=flat[i:i + STREAM_CHUNK].tobytes()))
                  for i in range(0, len(flat), STREAM_CHUNK))
        parts = [np.frombuffer(a.chunk.data_le, "<f8") for a in stub.ConvertStream(chunks)]
        return np.concatenate(parts).reshape(-1, 4)

    return [("HTTP JSON (requests defaults)", http_json),
            ("HTTP .npy, np.save / np.load", http_npy),
            ("HTTP .npy, copy-free", http_npy_copy_free),
            ("HTTP octet-stream, copy-free", http_raw), ("gRPC packed doubles", grpc_packed),
            ("gRPC bytes", grpc_bytes), (f"ConvertStream bytes x{STREAM_CHUNK}", convert_stream)]


def p50(f, m):
    times = []
    for _ in range(RUNS):
        t0 = time.perf_counter()
        f(m)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    http, target, stubs = sys.argv[1:4]
    sizes = [int(float(a)) for a in sys.argv[4:]] or [10_000, 100_000, 1_000_000]
    sys.path.insert(0, stubs)
    from versor.v1 import versor_pb2 as pb, versor_pb2_grpc as pb_grpc

    channel = grpc.insecure_channel(target, options=CHANNEL_OPTIONS)
    stub = pb_grpc.VersorServiceStub(channel)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}, "
          f"{os.cpu_count()} CPUs")
    failed = False
    for n in sizes:
        m = Rotation.random(n, random_state=7).as_matrix()
        want = Rotation.from_matrix(m).as_quat()
        base = p50(lambda m: Rotation.from_matrix(m).as_quat(), m)
        print(f"\nN = {n:,}")
        print(f"  {'path':34} {'p50 ms':>9} {'rotations/s':>13} {'x scipy':>8}  max |err|")
        print(f"  {'scipy in-process':34} {base * 1e3:9.2f} {n / base:13.3e} {1.0:8.2f}")
        # What bounds HTTP JSON from Python: encoding the request and decoding an answer of
        # the same size, with no server at all.
        answer_text = json.dumps({"data": want.ravel().tolist()})
        bound = p50(lambda m: (json.dumps(dict(OPTIONS, data=m.ravel().tolist())),
                               json.loads(answer_text)), m)
        print(f"  {'(json.dumps + json.loads alone)':34} {bound * 1e3:9.2f} {n / bound:13.3e} "
              f"{base / bound:8.2f}")
        for name, f in paths(http, pb, stub):
            err = same_up_to_sign(f(m), want)
            if err > 1e-12:
                failed = True
            t = p50(f, m)
            print(f"  {name:34} {t * 1e3:9.2f} {n / t:13.3e} {base / t:8.2f}  {err:.1e}"
                  + ("  WRONG" if err > 1e-12 else ""))
    print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
