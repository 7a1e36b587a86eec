// The versor gRPC API from Node (@grpc/grpc-js + @grpc/proto-loader): the lecture examples,
// one call of several operations, invalid inputs with their google.rpc.ErrorInfo reasons, and
// the health check. Run with `node --test` (npm test).
//
// The server is $VERSOR_GRPC_TARGET (host:port) when set (scripts/grpc-clients.sh starts one);
// otherwise this suite starts `versor serve` ($VERSOR_BIN, default
// $CARGO_TARGET_DIR/debug/versor or target/debug/versor) on a free port itself.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { createServer } from 'node:net';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import * as grpc from '@grpc/grpc-js';
import * as protoLoader from '@grpc/proto-loader';

import { decodeStatusDetails } from '../support/status.js';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const REPO = path.resolve(HERE, '..', '..', '..');
const PROTO_DIR = path.join(REPO, 'proto');
const HEALTH_PROTO = path.join(HERE, '..', 'support', 'health.proto');
const SERVICE = 'versor.v1.VersorService';

// Doubles and enums as plain JS values, optional fields present only when set.
const LOAD = { keepCase: true, longs: Number, enums: String, defaults: true, oneofs: true };
const versorDef = protoLoader.loadSync(path.join(PROTO_DIR, 'versor/v1/versor.proto'), {
  ...LOAD,
  includeDirs: [PROTO_DIR],
});
const healthDef = protoLoader.loadSync(HEALTH_PROTO, LOAD);
const VersorService = grpc.loadPackageDefinition(versorDef).versor.v1.VersorService;
const Health = grpc.loadPackageDefinition(healthDef).grpc.health.v1.Health;

let server = null;
let target = process.env.VERSOR_GRPC_TARGET;
let client;
let health;

function freePort() {
  return new Promise((resolve, reject) => {
    const s = createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

function versorBin() {
  if (process.env.VERSOR_BIN) return process.env.VERSOR_BIN;
  const targetDir = process.env.CARGO_TARGET_DIR ?? path.join(REPO, 'target');
  return path.join(targetDir, 'debug', 'versor');
}

function call(stub, method, request, options = {}) {
  return new Promise((resolve, reject) => {
    stub[method](request, options, (err, resp) => (err ? reject(err) : resolve(resp)));
  });
}

async function waitServing(h, seconds = 30) {
  const deadline = Date.now() + seconds * 1000;
  let last;
  while (Date.now() < deadline) {
    try {
      const resp = await call(h, 'Check', { service: '' }, { deadline: Date.now() + 1000 });
      if (resp.status === 'SERVING') return;
    } catch (e) {
      last = e;
    }
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`no SERVING gRPC server at ${target}: ${last}`);
}

before(async () => {
  if (!target) {
    target = `127.0.0.1:${await freePort()}`;
    server = spawn(versorBin(), ['serve', '--http-addr', '127.0.0.1:0', '--grpc-addr', target], {
      stdio: ['ignore', 'inherit', 'inherit'],
    });
  }
  const creds = grpc.credentials.createInsecure();
  client = new VersorService(target, creds);
  health = new Health(target, creds);
  await waitServing(health);
});

after(() => {
  client?.close();
  health?.close();
  if (server) server.kill('SIGTERM');
});

const q = (w, x, y, z) => ({ w, x, y, z });
const wxyz = (p) => [p.w, p.x, p.y, p.z];

function close(got, want, tol = 1e-12) {
  assert.equal(got.length, want.length);
  const diff = Math.max(...got.map((g, i) => Math.abs(g - want[i])));
  assert.ok(diff <= tol, `got ${got}, want ${want}, max difference ${diff}`);
}

test('lecture: multiply', async () => {
  const s3 = Math.sqrt(3);
  const resp = await call(client, 'Multiply', { a: q(1, 1, 0, 0), b: q(2, 0, -2 * s3, 0) });
  close(wxyz(resp.quaternion), [2, 2, -2 * s3, -2 * s3]);
});

test('lecture: from_axis_angle about x by 90 degrees', async () => {
  const resp = await call(client, 'FromAxisAngle', {
    axis: { x: 1, y: 0, z: 0 },
    angle: 90,
    degrees: true,
  });
  const h = Math.SQRT1_2;
  close(wxyz(resp.quaternion), [h, h, 0, 0]);
});

test('several operations', async () => {
  const h = Math.SQRT1_2;
  const qx90 = q(h, h, 0, 0);
  assert.ok(Math.abs((await call(client, 'Norm', { q: q(1, 2, 2, 4) })).norm - 5) < 1e-15);
  const v = (await call(client, 'RotateVector', { q: qx90, v: { x: 0, y: 1, z: 0 } })).vector;
  close([v.x, v.y, v.z], [0, 0, 1]);
  const d = await call(client, 'AngularDistance', { a: q(1, 0, 0, 0), b: qx90, degrees: true });
  assert.ok(Math.abs(d.angle - 90) < 1e-12);
  const m = (await call(client, 'ToMatrix', { q: qx90 })).matrix;
  close([m.r00, m.r01, m.r02, m.r10, m.r11, m.r12, m.r20, m.r21, m.r22], [1, 0, 0, 0, 0, -1, 0, 1, 0]);
  const e = await call(client, 'FromEuler', { seq: 'ZYX', angles: { first: 0, second: 0, third: 90 }, degrees: true });
  close(wxyz(e.quaternion), [h, h, 0, 0]);
  const r = await call(client, 'Random', { seed: 7, count: 2 });
  assert.equal(r.quaternions.length, 2);
});

const INVALID = [
  ['Normalize', { q: q(0, 0, 0, 0) }, 'invalid_quaternion', 'q'],
  ['FromMatrix', { matrix: { r00: -1, r11: 1, r22: 1 } }, 'not_a_rotation', 'matrix'],
  ['FromEuler', { seq: 'xYz', angles: { first: 0, second: 0, third: 0 } }, 'invalid_euler_sequence', 'seq'],
  ['Mean', { quaternions: [] }, 'shape_mismatch', 'quaternions'],
  ['Multiply', { b: q(1, 0, 0, 0) }, 'malformed_request', 'a'],
  ['Add', { a: q(Number.NaN, 0, 0, 0), b: q(1, 0, 0, 0) }, 'non_finite_input', null],
];

for (const [method, request, reason, field] of INVALID) {
  test(`invalid: ${method} → ${reason}`, async () => {
    const err = await call(client, method, request).then(
      () => assert.fail('expected an error'),
      (e) => e,
    );
    assert.equal(err.code, grpc.status.INVALID_ARGUMENT, err.details);
    const raw = err.metadata.get('grpc-status-details-bin')[0];
    assert.ok(raw, 'grpc-status-details-bin is present');
    const { code, errorInfo, badRequest } = decodeStatusDetails(raw);
    assert.equal(code, grpc.status.INVALID_ARGUMENT);
    assert.equal(errorInfo.reason, reason, err.details);
    assert.equal(errorInfo.domain, 'versor');
    if (field) assert.equal(badRequest.field_violations[0].field, field);
  });
}

test('health: SERVING overall and for the service', async () => {
  for (const service of ['', SERVICE]) {
    const resp = await call(health, 'Check', { service });
    assert.equal(resp.status, 'SERVING', service);
  }
});
