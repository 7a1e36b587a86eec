// The versor adapter protocol (docs/conformance.md, section 3) for JavaScript libraries: one JSON
// request per line on stdin, one JSON answer per line on stdout, strictly in turn.
//
// This file knows the wire shapes of versor's operations and nothing of any library. An adapter
// gives `serve` its `about` strings and a table {op: (input) => body}; a handler calls the
// readers below (which refuse a malformed request as skipped, since a library takes typed
// arguments and there is nothing to call) and may throw Unsupported.

import { createInterface } from "node:readline";

// stdout carries the protocol only: a library that logs must not corrupt it.
console.log = (...args) => console.error(...args);
console.info = console.log;

export class Unsupported extends Error {}

class Malformed extends Error {}

// The request fields of each operation: [required, optional]. Kept to the corpus's wire shapes
// (vectors/gen/wire.py says the same); an unknown or missing field is a malformed request.
const Q = "Q", V = "V", M = "M", N = "num", B = "bool", S = "seq";
const A2 = { a: Q, b: Q };
const A1 = { q: Q };
export const WIRE = {
  add: [A2, {}], subtract: [A2, {}], multiply: [A2, {}], conjugate: [A1, {}], norm: [A1, {}],
  normalize: [A1, {}], inverse: [A1, {}], divide_left: [A2, {}], divide_right: [A2, {}],
  dot: [A2, {}], exp: [A1, {}], log: [A1, {}], power: [{ q: Q, t: N }, {}],
  rotate_vector: [{ q: Q, v: V }, {}], relative: [A2, {}],
  angular_distance: [A2, { degrees: B }],
  slerp: [{ q0: Q, q1: Q, t: N }, { shortest: B }],
  mean: [{ quaternions: "listQ" }, { weights: "listnum" }],
  align_vectors: [{ a: "listV", b: "listV" }, { weights: "listnum" }],
  random: [{ seed: "u64" }, { count: "u64" }],
  from_axis_angle: [{ axis: V, angle: N }, { degrees: B }],
  to_axis_angle: [A1, { degrees: B }],
  from_rotation_vector: [{ rotation_vector: V }, { degrees: B }],
  to_rotation_vector: [A1, { degrees: B }],
  from_matrix: [{ matrix: M }, { orthonormalize: B, tolerance: N }],
  to_matrix: [A1, {}],
  from_euler: [{ seq: S, angles: V }, { degrees: B }],
  to_euler: [{ q: Q, seq: S }, { degrees: B }],
  from_mrp: [{ mrp: V }, {}], to_mrp: [A1, {}],
  compose: [{ a: "listnum", b: "listnum" }, { layout: "layout" }],
  rotate_vectors: [{ quaternions: "listnum", vectors: "listnum" }, { layout: "layout" }],
};

const SPECIAL = { NaN: NaN, Infinity: Infinity, "-Infinity": -Infinity };

function num(x, where) {
  if (typeof x === "string" && x in SPECIAL) return SPECIAL[x];
  if (typeof x !== "number") throw new Malformed(`${where}: not a number`);
  return x;
}

function value(type, x, where) {
  switch (type) {
    case N:
      return num(x, where);
    case B:
      if (typeof x !== "boolean") throw new Malformed(`${where}: not a boolean`);
      return x;
    case S:
      if (typeof x !== "string") throw new Malformed(`${where}: not a string`);
      return x;
    case "layout":
      if (x !== "wxyz" && x !== "xyzw") throw new Malformed(`${where}: not a layout`);
      return x;
    case "u64":
      if (!Number.isInteger(x) || x < 0) throw new Malformed(`${where}: not an unsigned integer`);
      return x;
    case Q: {
      const keys = x && typeof x === "object" && !Array.isArray(x) ? Object.keys(x).sort() : [];
      if (keys.join() !== "w,x,y,z") {
        throw new Malformed(`${where}: a quaternion is an object with exactly w, x, y, z`);
      }
      return { w: num(x.w, `${where}.w`), x: num(x.x, `${where}.x`), y: num(x.y, `${where}.y`),
        z: num(x.z, `${where}.z`) };
    }
    case V:
      if (!Array.isArray(x) || x.length !== 3) throw new Malformed(`${where}: not 3 numbers`);
      return x.map((c, i) => num(c, `${where}[${i}]`));
    case M:
      if (!Array.isArray(x) || x.length !== 3) throw new Malformed(`${where}: not 3 rows`);
      return x.map((r, i) => value(V, r, `${where}[${i}]`));
    default: {
      // listQ, listV, listnum
      if (!Array.isArray(x)) throw new Malformed(`${where}: not a list`);
      const item = type === "listnum" ? N : type.slice(4);
      return x.map((c, i) => value(item, c, `${where}[${i}]`));
    }
  }
}

// The request's fields as JavaScript values, absent optional fields left out.
function parse(op, input) {
  const [req, opt] = WIRE[op];
  if (!input || typeof input !== "object" || Array.isArray(input)) {
    throw new Malformed("the input is not an object");
  }
  for (const k of Object.keys(input)) {
    if (!(k in req) && !(k in opt)) throw new Malformed(`unknown field ${k}`);
  }
  const out = {};
  for (const [k, t] of Object.entries(req)) {
    if (!(k in input)) throw new Malformed(`missing field ${k}`);
    out[k] = value(t, input[k], k);
  }
  for (const [k, t] of Object.entries(opt)) {
    if (k in input) out[k] = value(t, input[k], k);
  }
  return out;
}

// JSON has no NaN or infinity: write them as the corpus does, as strings, so that a library's
// non-finite answer reaches the judge as what it is (never as null).
function encode(body) {
  return JSON.stringify(body, (_, v) => {
    if (typeof v === "number" && !Number.isFinite(v)) {
      return Number.isNaN(v) ? "NaN" : v > 0 ? "Infinity" : "-Infinity";
    }
    return v;
  });
}

function answer(about, handlers, line) {
  let req;
  try {
    req = JSON.parse(line);
  } catch (e) {
    return { error: "malformed_request", detail: `the request line is not JSON: ${e.message}` };
  }
  const { op, input } = req;
  if (op === "about") return about;
  if (!(op in handlers)) {
    return { unsupported: true, reason: `${about.library} has no ${op} operation` };
  }
  let args;
  try {
    args = parse(op, input);
  } catch (e) {
    if (e instanceof Malformed) {
      return {
        unsupported: true,
        reason: `malformed request (${e.message}): the library takes typed arguments, so there is nothing to call`,
      };
    }
    throw e;
  }
  try {
    return handlers[op](args);
  } catch (e) {
    if (e instanceof Unsupported) return { unsupported: true, reason: e.message };
    return { error: "raised", detail: String(e && e.message ? e.message : e) };
  }
}

export function serve(about, handlers) {
  const rl = createInterface({ input: process.stdin, crlfDelay: Infinity });
  rl.on("line", (line) => {
    if (line.trim() === "") return;
    process.stdout.write(encode(answer(about, handlers, line)) + "\n");
  });
}

// ---------------------------------------------------------------- Euler sequences
// versor's syntax (docs/conventions.md): three letters, UPPER = intrinsic, lower = extrinsic.
// Extrinsic "abc" with angles [p, q, r] is exactly intrinsic "CBA" with [r, q, p], so a library
// that only knows intrinsic orders can still say every Tait-Bryan sequence.
export function eulerOrder(seq) {
  const valid = /^([XYZ]{3}|[xyz]{3})$/.test(seq) && seq[0] !== seq[1] && seq[1] !== seq[2];
  if (!valid) return { raw: true };
  if (seq[0].toLowerCase() === seq[2].toLowerCase()) {
    throw new Unsupported(`proper Euler sequence ${seq}: the library has only Tait-Bryan orders`);
  }
  const intrinsic = seq === seq.toUpperCase();
  const order = intrinsic ? seq : [...seq.toUpperCase()].reverse().join("");
  return { raw: false, order, reversed: !intrinsic };
}

// Within 1e-7 rad of the singular middle angle (the contract's threshold), computed from the
// library's own angles: none of these libraries reports gimbal lock itself.
export function gimbalLock(middleRadians) {
  return Math.abs(Math.abs(middleRadians) - Math.PI / 2) <= 1e-7;
}

// ---------------------------------------------------------------- batches, item by item
// These libraries have no batch API: a batch is the single operation in a loop, which is what
// a user writes. Splitting the flat arrays into items is wire work; a length that is no whole
// number of items, or counts that neither match nor broadcast, have no library form (skipped).
function items(xs, width, field) {
  if (xs.length % width !== 0) {
    throw new Unsupported(`${field}: ${xs.length} numbers are no whole number of items: no library form`);
  }
  const out = [];
  for (let i = 0; i < xs.length; i += width) out.push(xs.slice(i, i + width));
  return out;
}

function count(n, m) {
  if (n === m || m === 1) return n;
  if (n === 1) return m;
  throw new Unsupported(`${n} items against ${m}: no broadcast, so no library form`);
}

const toQ = (c, xyzw) =>
  xyzw ? { w: c[3], x: c[0], y: c[1], z: c[2] } : { w: c[0], x: c[1], y: c[2], z: c[3] };
const fromQ = (q, xyzw) => (xyzw ? [q.x, q.y, q.z, q.w] : [q.w, q.x, q.y, q.z]);

// compose with the library's product `mul(a, b)` of wire quaternions -> wire quaternion
export function compose({ a, b, layout }, mul) {
  const xyzw = layout === "xyzw";
  const qa = items(a, 4, "a"), qb = items(b, 4, "b");
  const n = count(qa.length, qb.length);
  const out = [];
  for (let i = 0; i < n; i++) {
    const q = mul(toQ(qa[Math.min(i, qa.length - 1)], xyzw), toQ(qb[Math.min(i, qb.length - 1)], xyzw));
    out.push(...fromQ(q, xyzw));
  }
  return { quaternions: out };
}

// rotate_vectors with the library's `rotate(q, v)` (wire quaternion, [x, y, z]) -> [x, y, z]
export function rotateVectors({ quaternions, vectors, layout }, rotate) {
  const xyzw = layout === "xyzw";
  const qs = items(quaternions, 4, "quaternions"), vs = items(vectors, 3, "vectors");
  const n = count(qs.length, vs.length);
  const out = [];
  for (let i = 0; i < n; i++) {
    out.push(...rotate(toQ(qs[Math.min(i, qs.length - 1)], xyzw), vs[Math.min(i, vs.length - 1)]));
  }
  return { vectors: out };
}
