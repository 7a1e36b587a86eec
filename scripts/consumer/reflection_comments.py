"""A reflection client sees the proto's comments: the file descriptor that server reflection
serves for versor.v1.VersorService carries source info, and the comment of the Multiply RPC
is in it. Usage (with grpcio-reflection): reflection_comments.py, VERSOR_GRPC_TARGET set."""

import os
import sys

import grpc
from google.protobuf import descriptor_pb2
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc

channel = grpc.insecure_channel(os.environ["VERSOR_GRPC_TARGET"])
stub = reflection_pb2_grpc.ServerReflectionStub(channel)
req = reflection_pb2.ServerReflectionRequest(file_containing_symbol="versor.v1.VersorService")
resp = next(stub.ServerReflectionInfo(iter([req]), timeout=30))
comments = []
for raw in resp.file_descriptor_response.file_descriptor_proto:
    fd = descriptor_pb2.FileDescriptorProto.FromString(raw)
    comments += [loc.leading_comments for loc in fd.source_code_info.location if loc.leading_comments]
multiply = [c for c in comments if c.strip().startswith("multiply:")]
print(f"reflection: {len(comments)} comments in the served descriptor; Multiply's: "
      f"{multiply[0].strip() if multiply else None!r}")
sys.exit(0 if multiply else 1)
