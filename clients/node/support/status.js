// Decodes the `grpc-status-details-bin` trailer: a google.rpc.Status whose details hold a
// google.rpc.ErrorInfo (reason = versor's error code) and a google.rpc.BadRequest.
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import protobuf from 'protobufjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
// keepCase: the proto's own field names (field_violations), as the other loaders here use.
const root = new protobuf.Root().loadSync(path.join(HERE, 'rpc_status.proto'), { keepCase: true });
const Status = root.lookupType('google.rpc.Status');
const ErrorInfo = root.lookupType('google.rpc.ErrorInfo');
const BadRequest = root.lookupType('google.rpc.BadRequest');
const OPTS = { longs: Number, defaults: true, keepCase: true };

export function decodeStatusDetails(bytes) {
  const status = Status.decode(bytes);
  let errorInfo = null;
  let badRequest = null;
  for (const any of status.details) {
    if (any.type_url.endsWith('/google.rpc.ErrorInfo')) {
      errorInfo = ErrorInfo.toObject(ErrorInfo.decode(any.value), OPTS);
    } else if (any.type_url.endsWith('/google.rpc.BadRequest')) {
      badRequest = BadRequest.toObject(BadRequest.decode(any.value), OPTS);
    }
  }
  return { code: status.code, message: status.message, errorInfo, badRequest };
}
