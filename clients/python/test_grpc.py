"""The versor gRPC API from Python (grpcio): the lecture examples, one call of several
operations, invalid inputs with their google.rpc.ErrorInfo reasons, health and reflection."""

import math

import grpc
import pytest
from google.rpc import error_details_pb2, status_pb2
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha.proto_reflection_descriptor_database import (
    ProtoReflectionDescriptorDatabase,
)
from google.protobuf.descriptor_pool import DescriptorPool

SERVICE = "versor.v1.VersorService"


def quat(pb, w, x, y, z):
    return pb[0].Quaternion(w=w, x=x, y=y, z=z)


def components(q):
    return [q.w, q.x, q.y, q.z]


def close(got, want, tol=1e-12):
    assert len(got) == len(want)
    diff = max(abs(g - w) for g, w in zip(got, want))
    assert diff <= tol, f"got {got}, want {want}, max difference {diff:e}"


def details(err):
    """(grpc code, ErrorInfo, BadRequest) from the grpc-status-details-bin trailer."""
    raw = dict(err.trailing_metadata() or ()).get("grpc-status-details-bin")
    assert raw is not None, f"no status details in {err}"
    status = status_pb2.Status.FromString(raw)
    info, bad = error_details_pb2.ErrorInfo(), None
    for any_ in status.details:
        if any_.Is(error_details_pb2.ErrorInfo.DESCRIPTOR):
            any_.Unpack(info)
        elif any_.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            bad = error_details_pb2.BadRequest()
            any_.Unpack(bad)
    assert status.code == err.code().value[0]
    return err.code(), info, bad


def test_lecture_multiply(pb, stub):
    s3 = math.sqrt(3)
    resp = stub.Multiply(
        pb[0].MultiplyRequest(a=quat(pb, 1, 1, 0, 0), b=quat(pb, 2, 0, -2 * s3, 0))
    )
    close(components(resp.quaternion), [2, 2, -2 * s3, -2 * s3])


def test_lecture_from_axis_angle_degrees(pb, stub):
    resp = stub.FromAxisAngle(
        pb[0].FromAxisAngleRequest(axis=pb[0].Vector3(x=1), angle=90, degrees=True)
    )
    h = math.sqrt(0.5)
    close(components(resp.quaternion), [h, h, 0, 0])


def test_several_operations(pb, stub):
    m = pb[0]
    h = math.sqrt(0.5)
    qx90 = quat(pb, h, h, 0, 0)
    assert stub.Norm(m.NormRequest(q=quat(pb, 1, 2, 2, 4))).norm == pytest.approx(5, abs=1e-15)
    close(components(stub.Conjugate(m.ConjugateRequest(q=qx90)).quaternion), [h, -h, 0, 0])
    v = stub.RotateVector(m.RotateVectorRequest(q=qx90, v=m.Vector3(y=1))).vector
    close([v.x, v.y, v.z], [0, 0, 1])
    # shortest defaults to true when absent: halfway from identity to −identity stays put.
    s = stub.Slerp(m.SlerpRequest(q0=quat(pb, 1, 0, 0, 0), q1=quat(pb, -1, 0, 0, 0), t=0.5))
    close([abs(c) for c in components(s.quaternion)], [1, 0, 0, 0])
    mat = stub.ToMatrix(m.ToMatrixRequest(q=qx90)).matrix
    close([mat.r00, mat.r01, mat.r02, mat.r10, mat.r11, mat.r12, mat.r20, mat.r21, mat.r22],
          [1, 0, 0, 0, 0, -1, 0, 1, 0])
    back = stub.FromMatrix(m.FromMatrixRequest(matrix=mat)).quaternion
    close(components(back), [h, h, 0, 0])
    e = stub.ToEuler(m.ToEulerRequest(q=qx90, seq="XYZ", degrees=True))
    close([e.angles.first, e.angles.second, e.angles.third], [90, 0, 0])
    assert not e.gimbal_lock
    r = stub.Random(m.RandomRequest(seed=42, count=3))
    assert len(r.quaternions) == 3
    assert components(r.quaternions[0]) == components(
        stub.Random(m.RandomRequest(seed=42)).quaternions[0]
    )
    mean = stub.Mean(m.MeanRequest(quaternions=[qx90, quat(pb, -h, -h, 0, 0)]))
    close(components(mean.quaternion), [h, h, 0, 0])


def invalid_cases(m):
    q = lambda w, x, y, z: m.Quaternion(w=w, x=x, y=y, z=z)  # noqa: E731
    ident = q(1, 0, 0, 0)
    reflection = m.Matrix3(r00=-1, r11=1, r22=1)
    return [
        ("Normalize", m.NormalizeRequest(q=q(0, 0, 0, 0)), "invalid_quaternion", "q"),
        ("DivideLeft", m.DivideLeftRequest(a=q(0, 0, 0, 0), b=ident), "invalid_quaternion", "a"),
        ("FromMatrix", m.FromMatrixRequest(matrix=reflection), "not_a_rotation", "matrix"),
        ("FromEuler", m.FromEulerRequest(seq="XXY", angles=m.EulerAngles()),
         "invalid_euler_sequence", "seq"),
        ("FromAxisAngle", m.FromAxisAngleRequest(axis=m.Vector3(), angle=1), "invalid_axis", None),
        ("Mean", m.MeanRequest(quaternions=[ident], weights=[-1]), "invalid_weights", None),
        ("Mean", m.MeanRequest(), "shape_mismatch", "quaternions"),
        ("Add", m.AddRequest(a=q(float("nan"), 0, 0, 0), b=ident), "non_finite_input", None),
        ("Multiply", m.MultiplyRequest(b=ident), "malformed_request", "a"),
        ("Random", m.RandomRequest(seed=1, count=0), "shape_mismatch", "count"),
        ("FromMatrix", m.FromMatrixRequest(matrix=m.Matrix3(r00=1, r11=1, r22=1), tolerance=-1),
         "malformed_request", "tolerance"),
    ]


@pytest.mark.parametrize("index", range(11))
def test_invalid_input_has_its_reason(pb, stub, index):
    method, request, reason, field = invalid_cases(pb[0])[index]
    with pytest.raises(grpc.RpcError) as caught:
        getattr(stub, method)(request)
    code, info, bad = details(caught.value)
    assert code == grpc.StatusCode.INVALID_ARGUMENT
    assert info.reason == reason, caught.value.details()
    assert info.domain == "versor"
    if field is not None:
        assert bad is not None and bad.field_violations[0].field == field


def test_random_count_over_the_limit_is_resource_exhausted(pb, stub):
    with pytest.raises(grpc.RpcError) as caught:
        stub.Random(pb[0].RandomRequest(seed=1, count=2**63))
    code, info, _ = details(caught.value)
    assert code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert info.reason == "batch_too_large"


def test_health_serving(channel):
    health = health_pb2_grpc.HealthStub(channel)
    for service in ("", SERVICE):
        resp = health.Check(health_pb2.HealthCheckRequest(service=service))
        assert resp.status == health_pb2.HealthCheckResponse.SERVING, service


def test_reflection_lists_and_describes_the_service(channel):
    db = ProtoReflectionDescriptorDatabase(channel)
    services = db.get_services()
    assert SERVICE in services
    assert "grpc.health.v1.Health" in services
    desc = DescriptorPool(db).FindServiceByName(SERVICE)
    methods = {m.name for m in desc.methods}
    assert {"Multiply", "FromAxisAngle", "DivideLeft", "ConvertStream"} <= methods
