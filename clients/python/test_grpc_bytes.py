"""The bytes form of the batch arrays (``data_le`` beside ``data``, …) from grpcio, as a numpy
client sends ``a.tobytes()``: the same bits as the packed doubles, for Convert, Compose,
RotateVectors and ConvertStream, and the two refusals (both forms, ragged bytes). Without numpy:
``struct`` packs little-endian f64 the same way."""

import struct

import grpc
import pytest
from google.rpc import error_details_pb2, status_pb2

from test_grpc_batch import matrix_request, to_matrices, unit_quaternions

N = 20_000


def le(values):
    return struct.pack(f"<{len(values)}d", *values)


@pytest.fixture(scope="module")
def stub(pb, target):
    opts = [("grpc.max_receive_message_length", 64 << 20), ("grpc.max_send_message_length", 64 << 20)]
    with grpc.insecure_channel(target, options=opts) as ch:
        yield pb[1].VersorServiceStub(ch)


def test_convert_bytes_are_the_packed_answer_bit_for_bit(pb, stub):
    matrices = to_matrices(unit_quaternions(N, 5))
    packed = stub.Convert(matrix_request(pb, matrices), timeout=60)
    m = pb[0]
    request = m.ConvertRequest(**{"from": m.REPRESENTATION_MATRIX}, to=m.REPRESENTATION_QUATERNION,
                               data_le=le(matrices))
    answer = stub.Convert(request, timeout=60)
    assert len(answer.data) == 0, "a bytes request is answered in bytes"
    assert answer.data_le == le(list(packed.data))


def test_compose_and_rotate_vectors_bytes(pb, stub):
    m = pb[0]
    a, b = unit_quaternions(N, 6), unit_quaternions(N, 7)
    packed = stub.Compose(m.ComposeRequest(a=a, b=b), timeout=60)
    answer = stub.Compose(m.ComposeRequest(a_le=le(a), b_le=le(b)), timeout=60)
    assert answer.quaternions_le == le(list(packed.quaternions))
    v = [float(i % 13 - 6) for i in range(3 * N)]
    packed = stub.RotateVectors(m.RotateVectorsRequest(quaternions=a, vectors=v), timeout=60)
    answer = stub.RotateVectors(m.RotateVectorsRequest(quaternions_le=le(a), vectors_le=le(v)),
                                timeout=60)
    assert answer.vectors_le == le(list(packed.vectors))


def test_convert_stream_chunks_in_bytes(pb, stub):
    m = pb[0]
    matrices = to_matrices(unit_quaternions(3000, 8))
    chunks = [matrices[i : i + 9000] for i in range(0, len(matrices), 9000)]
    requests = (m.ConvertStreamRequest(chunk=m.ConvertRequest(
        **{"from": m.REPRESENTATION_MATRIX}, to=m.REPRESENTATION_QUATERNION, data_le=le(c)))
        for c in chunks)
    got = b"".join(r.chunk.data_le for r in stub.ConvertStream(requests, timeout=60))
    assert got == le(list(stub.Convert(matrix_request(pb, matrices), timeout=60).data))


@pytest.mark.parametrize("kwargs,field", [
    ({"a": [1.0, 0, 0, 0], "a_le": le([1.0, 0, 0, 0]), "b": [1.0, 0, 0, 0]}, "a_le"),
    ({"a": [1.0, 0, 0, 0], "b_le": b"\0" * 31}, "b_le"),
])
def test_both_forms_or_ragged_bytes_are_malformed(pb, stub, kwargs, field):
    with pytest.raises(grpc.RpcError) as err:
        stub.Compose(pb[0].ComposeRequest(**kwargs), timeout=30)
    assert err.value.code() == grpc.StatusCode.INVALID_ARGUMENT
    status = status_pb2.Status.FromString(dict(err.value.trailing_metadata())["grpc-status-details-bin"])
    info, bad = error_details_pb2.ErrorInfo(), error_details_pb2.BadRequest()
    for d in status.details:
        if d.Is(info.DESCRIPTOR):
            d.Unpack(info)
        elif d.Is(bad.DESCRIPTOR):
            d.Unpack(bad)
    assert info.reason == "malformed_request"
    assert bad.field_violations[0].field == field
