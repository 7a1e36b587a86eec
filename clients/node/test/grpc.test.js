// The versor gRPC API from Node (@grpc/grpc-js + @grpc/proto-loader): the lecture examples,
// one call of several operations, invalid inputs with their google.rpc.ErrorInfo reasons, and
// the health check. Run with `node --test` (npm test).
//
// The batch RPCs: a unary Convert of 10⁵ matrices checked against the HTTP door's answer for
// the same input, and ConvertStream (chunks in order, an error chunk, an empty stream).
//
// The server is $VERSOR_GRPC_TARGET (host:port) with its HTTP door at $VERSOR_HTTP_URL when set
// (scripts/grpc-clients.sh starts one); otherwise this suite starts `versor serve` ($VERSOR_BIN,
// default $CARGO_TARGET_DIR/debug/versor or target/debug/versor) on free ports itself.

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
let httpUrl = process.env.VERSOR_HTTP_URL;
let client;
// For the batch checks: answers of 10⁵ quaternions (3.2 MB) are near grpc-js's 4 MB default.
let bigClient;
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
    const http = `127.0.0.1:${await freePort()}`;
    httpUrl = `http://${http}`;
    server = spawn(versorBin(), ['serve', '--http-addr', http, '--grpc-addr', target], {
      stdio: ['ignore', 'inherit', 'inherit'],
    });
  } else if (!httpUrl) {
    throw new Error('VERSOR_GRPC_TARGET is set but VERSOR_HTTP_URL is not: the batch checks ' +
      'compare the gRPC answers with the HTTP ones of the same server');
  }
  httpUrl = httpUrl.replace(/\/$/, '');
  const creds = grpc.credentials.createInsecure();
  client = new VersorService(target, creds);
  bigClient = new VersorService(target, creds, {
    'grpc.max_receive_message_length': 64 << 20,
    'grpc.max_send_message_length': 64 << 20,
  });
  health = new Health(target, creds);
  await waitServing(health);
});

after(() => {
  client?.close();
  bigClient?.close();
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

// ---------------------------------------------------------------------------------------------
// Batch.

const N = 100_000;
const CHUNK = 10_000;

// mulberry32: a small seeded PRNG, so every run converts the same rotations.
function rng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

// n random unit quaternions, flat w, x, y, z (Gaussian components by Box–Muller).
function unitQuaternions(n, seed) {
  const u = rng(seed);
  const gauss = () => Math.sqrt(-2 * Math.log(1 - u())) * Math.cos(2 * Math.PI * u());
  const out = new Float64Array(4 * n);
  for (let i = 0; i < n; ) {
    const q = [gauss(), gauss(), gauss(), gauss()];
    const norm = Math.hypot(...q);
    if (norm < 1e-3) continue;
    for (let k = 0; k < 4; k++) out[4 * i + k] = q[k] / norm;
    i++;
  }
  return out;
}

// The contract's formula R(q), row-major.
function toMatrices(qs) {
  const n = qs.length / 4;
  const out = new Array(9 * n);
  for (let i = 0; i < n; i++) {
    const [w, x, y, z] = qs.subarray(4 * i, 4 * i + 4);
    out.splice(9 * i, 9,
      1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y));
  }
  return out;
}

const QUATERNIONS = unitQuaternions(N, 20240611);
const MATRICES = toMatrices(QUATERNIONS);
const matrixRequest = (data) => ({
  from: 'REPRESENTATION_MATRIX',
  to: 'REPRESENTATION_QUATERNION',
  data,
});

// Runs a ConvertStream: resolves { answers, error } once the stream ends either way.
function convertStream(chunks) {
  return new Promise((resolve) => {
    const answers = [];
    const call = bigClient.ConvertStream({ deadline: Date.now() + 120_000 });
    call.on('data', (resp) => answers.push(resp.chunk));
    call.on('error', (error) => resolve({ answers, error }));
    call.on('end', () => resolve({ answers, error: null }));
    for (const data of chunks) call.write({ chunk: matrixRequest(data) });
    call.end();
  });
}

test('batch: Convert of 1e5 matrices equals the HTTP answer, number for number', async () => {
  const resp = await call(bigClient, 'Convert', matrixRequest(MATRICES), {
    deadline: Date.now() + 120_000,
  });
  assert.equal(resp.data.length, 4 * N);
  const http = await fetch(`${httpUrl}/v1/convert`, {
    method: 'POST',
    headers: { 'content-type': 'application/json' },
    body: JSON.stringify({ from: 'matrix', to: 'quaternion', data: MATRICES }),
  });
  assert.equal(http.status, 200, await http.clone().text());
  const want = (await http.json()).data;
  // The same core behind both doors, and JSON numbers round-trip: identical doubles.
  assert.deepEqual(resp.data, want);
  // And it is the rotation we started from, up to the sign (canonical: w > 0).
  let worst = 0;
  for (let i = 0; i < N; i++) {
    const a = resp.data.slice(4 * i, 4 * i + 4);
    const b = QUATERNIONS.subarray(4 * i, 4 * i + 4);
    const sign = a.reduce((s, x, k) => s + x * b[k], 0) >= 0 ? 1 : -1;
    for (let k = 0; k < 4; k++) worst = Math.max(worst, Math.abs(a[k] - sign * b[k]));
    assert.ok(a[0] >= 0);
  }
  assert.ok(worst <= 1e-12, `max difference ${worst}`);
});

test('batch: ConvertStream in chunks equals the unary answer', async () => {
  const unary = await call(bigClient, 'Convert', matrixRequest(MATRICES), {
    deadline: Date.now() + 120_000,
  });
  const chunks = [];
  for (let s = 0; s < N; s += CHUNK) chunks.push(MATRICES.slice(9 * s, 9 * (s + CHUNK)));
  const { answers, error } = await convertStream(chunks);
  assert.equal(error, null);
  assert.equal(answers.length, N / CHUNK);
  assert.deepEqual(answers.flatMap((a) => a.data), unary.data);
});

test('batch: a bad chunk ends ConvertStream, naming the chunk and the item', async () => {
  const good = MATRICES.slice(0, 900);
  const bad = good.slice();
  bad[9 * 42 + 4] += 0.5; // item 42 of chunk 2 is not orthogonal
  const { answers, error } = await convertStream([good, good, bad, good]);
  assert.equal(answers.length, 2, 'the chunks before the bad one are answered');
  assert.ok(error, 'the stream fails');
  assert.equal(error.code, grpc.status.INVALID_ARGUMENT, error.details);
  const { errorInfo } = decodeStatusDetails(error.metadata.get('grpc-status-details-bin')[0]);
  assert.equal(errorInfo.reason, 'not_a_rotation');
  assert.equal(errorInfo.metadata.chunk, '2');
  assert.equal(errorInfo.metadata.item, '42');
  assert.match(error.details, /chunk 2: item 42:/);
});

test('batch: an empty ConvertStream answers nothing', async () => {
  const { answers, error } = await convertStream([]);
  assert.equal(error, null);
  assert.equal(answers.length, 0);
});
