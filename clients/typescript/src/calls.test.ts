// Calls versor through types generated from its OpenAPI document (openapi-typescript) and the
// openapi-fetch client: multiply, from_matrix and convert, each checked against the corpus
// vectors the answers must match (expected values and error codes come from vectors/).
// Run by scripts/consumer/typescript-client.sh, with VERSOR_HTTP_URL set.
import { readFileSync } from 'node:fs';
import { test } from 'node:test';
import assert from 'node:assert/strict';
import createClient from 'openapi-fetch';
import type { components, paths } from '../generated/versor.js';

type Quaternion = components['schemas']['QuaternionResult'];

interface Vector {
  id: string;
  input: unknown;
  result: string;
  expected?: unknown;
  rule?: string;
  tol?: number;
  error?: string;
}

const base = process.env.VERSOR_HTTP_URL;
if (!base) throw new Error('VERSOR_HTTP_URL is not set');
const client = createClient<paths>({ baseUrl: base });

function vector(file: string, id: string): Vector {
  const doc = JSON.parse(readFileSync(new URL(`../../../../vectors/${file}`, import.meta.url), 'utf8')) as {
    tests: Vector[];
  };
  const t = doc.tests.find((x) => x.id === id);
  if (!t) throw new Error(`no vector ${id} in ${file}`);
  return t;
}

function numbers(x: unknown): number[] {
  if (typeof x === 'number') return [x];
  if (Array.isArray(x)) return x.flatMap(numbers);
  if (x && typeof x === 'object') return Object.values(x).flatMap(numbers);
  return [];
}

// The corpus rules `abs` and `rel` (vectors/README.md): |got − expected| ≤ tol, times the
// largest |number| of the expected answer for `rel`.
function matches(v: Vector, got: unknown): void {
  assert.ok(v.rule === 'abs' || v.rule === 'rel', `${v.id}: rule ${v.rule} is not abs or rel`);
  const want = numbers(v.expected);
  const have = numbers(got);
  assert.equal(have.length, want.length, `${v.id}: ${have.length} numbers, expected ${want.length}`);
  const scale = v.rule === 'rel' ? Math.max(...want.map(Math.abs)) : 1;
  want.forEach((w, i) => {
    const g = have[i] ?? NaN;
    assert.ok(Math.abs(g - w) <= (v.tol ?? 0) * scale, `${v.id} #${i}: got ${g}, expected ${w}`);
  });
}

test('multiply: the lecture product qa·qb', async () => {
  const v = vector('lecture.json', 'lecture/multiply-qa-qb');
  const body = v.input as paths['/v1/multiply']['post']['requestBody']['content']['application/json'];
  const { data, error, response } = await client.POST('/v1/multiply', { body });
  assert.equal(response.status, 200, JSON.stringify(error));
  assert.ok(data);
  const q: Quaternion = data.quaternion;
  matches(v, { quaternion: { w: q.w, x: q.x, y: q.y, z: q.z } });
});

test('from_matrix: a valid matrix, then a perturbed one refused with the corpus error code', async () => {
  const v = vector('from_matrix.json', 'from_matrix/identity');
  const { data } = await client.POST('/v1/from_matrix', {
    body: v.input as paths['/v1/from_matrix']['post']['requestBody']['content']['application/json'],
  });
  assert.ok(data);
  matches(v, { quaternion: data.quaternion });

  const w = vector('from_matrix.json', 'from_matrix/nonorth-5e-6-rejected-0');
  const bad = await client.POST('/v1/from_matrix', {
    body: w.input as paths['/v1/from_matrix']['post']['requestBody']['content']['application/json'],
  });
  assert.equal(bad.data, undefined);
  assert.equal(bad.error?.code, w.error);
});

test('convert: a batch of matrices to quaternions (corpus vector)', async () => {
  const v = vector('convert.json', 'convert/matrix-to-quaternion');
  const { data, response } = await client.POST('/v1/convert', {
    body: v.input as paths['/v1/convert']['post']['requestBody']['content']['application/json'],
  });
  assert.equal(response.status, 200);
  // A batch answer may also be .npy, .npz or raw f64 (typed string); a JSON request gets JSON.
  assert.ok(data && typeof data !== 'string');
  const out: number[] = data.data;
  matches(v, { data: out });
});
