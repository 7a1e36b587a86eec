"""gRPC over TLS and mTLS from Python grpcio (`ssl_channel_credentials`) against `versor serve`.

Usage: grpcio_tls.py TARGET DIR, where DIR holds ca.pem (the server's CA), client.pem and
client.key (a client certificate from the CA versor was given with --tls-client-ca), and
other-ca.pem (a CA that signed nothing versor serves). Exits non-zero on the first failure.
"""

import sys

import grpc
from grpc_health.v1 import health_pb2, health_pb2_grpc


def check(target, creds):
    with grpc.secure_channel(target, creds, options=[("grpc.ssl_target_name_override", "localhost")]) as ch:
        stub = health_pb2_grpc.HealthStub(ch)
        return stub.Check(health_pb2.HealthCheckRequest(service=""), timeout=5).status


def refused(target, creds):
    try:
        check(target, creds)
    except grpc.RpcError as e:
        return e.code() == grpc.StatusCode.UNAVAILABLE
    return False


def main():
    target, d = sys.argv[1], sys.argv[2]
    read = lambda name: open(f"{d}/{name}", "rb").read()
    good = grpc.ssl_channel_credentials(
        root_certificates=read("ca.pem"),
        private_key=read("client.key"),
        certificate_chain=read("client.pem"),
    )
    status = check(target, good)
    assert status == health_pb2.HealthCheckResponse.SERVING, status
    print("grpcio: CA and client certificate: SERVING")
    assert refused(target, grpc.ssl_channel_credentials(root_certificates=read("ca.pem")))
    print("grpcio: no client certificate: refused (UNAVAILABLE)")
    wrong = grpc.ssl_channel_credentials(
        root_certificates=read("other-ca.pem"),
        private_key=read("client.key"),
        certificate_chain=read("client.pem"),
    )
    assert refused(target, wrong)
    print("grpcio: a CA that did not sign the server: refused (UNAVAILABLE)")
    print("3 passed, 0 failed")


if __name__ == "__main__":
    main()
