"""The batch RPCs from Python (grpcio): a unary Convert of 10⁵ matrices checked number for
number against the HTTP door's answer for the same input, and the same matrices through
ConvertStream in chunks, with an error chunk ending the stream."""

import json
import math
import random
import urllib.request

import grpc
import pytest
from google.rpc import error_details_pb2, status_pb2

N = 100_000
CHUNK = 10_000
SEED = 20240611


def unit_quaternions(n, seed):
    """n seeded random unit quaternions, flat w, x, y, z (Gaussian components: uniform rotations)."""
    rng = random.Random(seed)
    out = []
    while len(out) < 4 * n:
        q = [rng.gauss(0.0, 1.0) for _ in range(4)]
        norm = math.sqrt(sum(c * c for c in q))
        if norm > 1e-3:
            out.extend(c / norm for c in q)
    return out


def to_matrices(qs):
    """The contract's formula R(q), row-major, 9 numbers per unit quaternion."""
    out = []
    for i in range(0, len(qs), 4):
        w, x, y, z = qs[i : i + 4]
        out += [
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ]  # fmt: skip
    return out


@pytest.fixture(scope="module")
def quaternions():
    return unit_quaternions(N, SEED)


@pytest.fixture(scope="module")
def matrices(quaternions):
    return to_matrices(quaternions)


@pytest.fixture(scope="module")
def big_channel(target):
    # Answers of 10⁵ quaternions are 3.2 MB, near grpcio's default 4 MB receive limit.
    opts = [("grpc.max_receive_message_length", 64 << 20), ("grpc.max_send_message_length", 64 << 20)]
    with grpc.insecure_channel(target, options=opts) as ch:
        yield ch


@pytest.fixture(scope="module")
def big_stub(pb, big_channel):
    return pb[1].VersorServiceStub(big_channel)


def matrix_request(pb, data):
    m = pb[0]
    return m.ConvertRequest(
        **{"from": m.REPRESENTATION_MATRIX}, to=m.REPRESENTATION_QUATERNION, data=data
    )


def http_convert(http_url, body):
    req = urllib.request.Request(
        f"{http_url}/v1/convert",
        data=json.dumps(body).encode(),
        headers={"Content-Type": "application/json"},
        method="POST",
    )
    with urllib.request.urlopen(req, timeout=120) as resp:
        assert resp.status == 200
        return json.load(resp)


def test_convert_1e5_matrices_matches_http_bit_for_bit(pb, big_stub, http_url, quaternions, matrices):
    resp = big_stub.Convert(matrix_request(pb, matrices), timeout=120)
    got = list(resp.data)
    assert len(got) == 4 * N
    want = http_convert(http_url, {"from": "matrix", "to": "quaternion", "data": matrices})["data"]
    # The same core behind both doors, and JSON numbers round-trip: identical doubles.
    assert got == want, "gRPC and HTTP answers differ"
    # And the answer is the rotation we started from, up to the sign (canonical w > 0).
    worst = 0.0
    for i in range(0, 4 * N, 4):
        a, b = got[i : i + 4], quaternions[i : i + 4]
        sign = 1.0 if sum(x * y for x, y in zip(a, b)) >= 0 else -1.0
        worst = max(worst, max(abs(x - sign * y) for x, y in zip(a, b)))
        assert a[0] >= 0
    assert worst <= 1e-12, f"max difference {worst:e}"


def test_convert_stream_in_chunks_equals_the_unary_answer(pb, big_stub, matrices):
    unary = list(big_stub.Convert(matrix_request(pb, matrices), timeout=120).data)
    requests = (
        pb[0].ConvertStreamRequest(chunk=matrix_request(pb, matrices[9 * s : 9 * (s + CHUNK)]))
        for s in range(0, N, CHUNK)
    )
    answers = list(big_stub.ConvertStream(requests, timeout=120))
    assert len(answers) == N // CHUNK
    streamed = [x for a in answers for x in a.chunk.data]
    assert streamed == unary


def test_convert_stream_error_names_chunk_and_item(pb, big_stub, matrices):
    bad = list(matrices[: 9 * 100])
    bad[9 * 42 + 4] += 0.5  # item 42 of chunk 2 is not orthogonal
    chunks = [matrices[: 9 * 100], matrices[9 * 100 : 9 * 200], bad, matrices[: 9 * 100]]
    requests = [pb[0].ConvertStreamRequest(chunk=matrix_request(pb, c)) for c in chunks]
    call = big_stub.ConvertStream(iter(requests), timeout=60)
    got = []
    with pytest.raises(grpc.RpcError) as exc:
        for answer in call:
            got.append(answer)
    assert len(got) == 2, "the chunks before the bad one are answered"
    err = exc.value
    assert err.code() == grpc.StatusCode.INVALID_ARGUMENT
    raw = dict(err.trailing_metadata() or ()).get("grpc-status-details-bin")
    status = status_pb2.Status.FromString(raw)
    info = error_details_pb2.ErrorInfo()
    assert any(d.Unpack(info) for d in status.details if d.Is(info.DESCRIPTOR))
    assert info.reason == "not_a_rotation"
    assert info.metadata["chunk"] == "2"
    assert info.metadata["item"] == "42"
    assert "chunk 2: item 42:" in err.details()


def test_convert_stream_of_nothing(pb, big_stub):
    assert list(big_stub.ConvertStream(iter([]), timeout=30)) == []
