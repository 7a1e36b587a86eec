"""A bounded gRPC load for deploy/scale-out.sh: W threads call versor for D seconds (mixed single
operations and batches) through one grpcio channel, and print one JSON line of counts by status
code. With --service-config the channel loads that gRPC service config (retry policy, and
round_robin over a multi-address target such as ipv4:127.0.0.1:A,127.0.0.1:B); without it the
channel does no retries, so every failure the target lets through is counted.

Stubs are generated from proto/ into a temporary directory by grpcio-tools, never checked in.
"""

import argparse
import collections
import json
import random
import sys
import tempfile
import threading
import time
from pathlib import Path

import grpc
from grpc_tools import protoc

ROOT = Path(__file__).resolve().parent.parent


def stubs():
    out = tempfile.mkdtemp(prefix="versor-stubs-")
    well_known = Path(protoc.__file__).parent / "_proto"
    args = ["grpc_tools.protoc", f"-I{ROOT / 'proto'}", f"-I{well_known}",
            f"--python_out={out}", f"--grpc_python_out={out}", "versor/v1/versor.proto"]
    if protoc.main(args) != 0:
        sys.exit("grpc_tools.protoc failed")
    sys.path.insert(0, out)
    from versor.v1 import versor_pb2, versor_pb2_grpc  # noqa: PLC0415
    return versor_pb2, versor_pb2_grpc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--target", required=True)
    ap.add_argument("--seconds", type=float, default=20)
    ap.add_argument("--workers", type=int, default=16)
    ap.add_argument("--max-requests", type=int, default=2_000_000)
    ap.add_argument("--service-config", type=Path)
    a = ap.parse_args()

    pb, pb_grpc = stubs()
    options = [("grpc.enable_retries", 1 if a.service_config else 0)]
    if "," in a.target:
        # grpcio would send the whole address list as :authority, which the server's HTTP/2
        # stack rejects (RST_STREAM PROTOCOL_ERROR): a comma is not valid in an authority.
        options.append(("grpc.default_authority", "versor"))
    if a.service_config:
        options.append(("grpc.service_config", a.service_config.read_text()))
    channel = grpc.insecure_channel(a.target, options=options)
    grpc.channel_ready_future(channel).result(timeout=10)
    stub = pb_grpc.VersorServiceStub(channel)

    q = pb.Quaternion(w=0.9, x=0.1, y=0.3, z=0.3)
    n = 64
    quats = [c for _ in range(n) for c in (0.8, 0.2, 0.4, 0.4)]
    vecs = [c for i in range(n) for c in (1.0, float(i), -2.0)]
    calls = [
        lambda: stub.Multiply(pb.MultiplyRequest(a=q, b=q), timeout=10),
        lambda: stub.RotateVector(pb.RotateVectorRequest(q=q, v=pb.Vector3(x=1, y=2, z=3)),
                                  timeout=10),
        lambda: stub.RotateVectors(pb.RotateVectorsRequest(quaternions=quats, vectors=vecs),
                                   timeout=10),
        lambda: stub.Compose(pb.ComposeRequest(a=quats, b=quats), timeout=10),
    ]

    counts = collections.Counter()
    first_error = {}
    lock = threading.Lock()
    sent = [0]
    deadline = time.monotonic() + a.seconds

    def worker(seed):
        rng = random.Random(seed)
        local = collections.Counter()
        while time.monotonic() < deadline:
            with lock:
                if sent[0] >= a.max_requests:
                    break
                sent[0] += 1
            try:
                rng.choice(calls)()
                local["OK"] += 1
            except grpc.RpcError as e:
                local[e.code().name] += 1
                first_error.setdefault(e.code().name, e.details())
        with lock:
            counts.update(local)

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(a.workers)]
    start = time.monotonic()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.monotonic() - start
    total = sum(counts.values())
    print(json.dumps({"target": a.target, "seconds": round(elapsed, 1), "requests": total,
                      "ok": counts["OK"], "failed": total - counts["OK"],
                      "by_code": dict(counts), "first_error": first_error, "rps": round(total / elapsed)}))


if __name__ == "__main__":
    main()
