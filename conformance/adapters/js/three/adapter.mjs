// versor conformance adapter for three.js (Quaternion, Matrix4, Euler, Vector3).
//
// three stores quaternions as (x, y, z, w), matrices column-major (Matrix4.set takes row-major
// arguments), Euler angles by axis (e.x, e.y, e.z) with an intrinsic order string, radians.
// Quaternions used as rotations go through three's own normalize() first, as the contract
// normalises them and three's rotation methods assume unit quaternions.

import { readFileSync } from "node:fs";
import { Euler, MathUtils, Matrix4, Quaternion, Vector3 } from "three";
import {
  compose, eulerOrder, gimbalLock, rotateVectors, serve, Unsupported,
} from "../_shared/protocol.mjs";

const version = JSON.parse(
  readFileSync(new URL("../node_modules/three/package.json", import.meta.url)),
).version;

const quat = (q) => new Quaternion(q.x, q.y, q.z, q.w);
const rot = (q) => quat(q).normalize();
const wire = (q) => ({ quaternion: { w: q.w, x: q.x, y: q.y, z: q.z } });
const vec = (v) => new Vector3(v[0], v[1], v[2]);

function noOption(args, name, why) {
  if (args[name]) throw new Unsupported(`three has no ${name} option${why ? `: ${why}` : ""}`);
}

// Angles in sequence order -> an Euler (angles by axis); see protocol.mjs for the mapping.
function toEuler(seq, angles) {
  const m = eulerOrder(seq);
  if (m.raw) return new Euler(angles[0], angles[1], angles[2], seq);
  const inOrder = m.reversed ? [...angles].reverse() : angles;
  const e = new Euler(0, 0, 0, m.order);
  [...m.order].forEach((axis, i) => {
    e[axis.toLowerCase()] = inOrder[i];
  });
  return e;
}

const handlers = {
  compose: (args) => compose(args, (a, b) => wire(new Quaternion().multiplyQuaternions(quat(a), quat(b))).quaternion),
  rotate_vectors: (args) => rotateVectors(args, (q, v) => vec(v).applyQuaternion(rot(q)).toArray()),
  multiply: ({ a, b }) => wire(new Quaternion().multiplyQuaternions(quat(a), quat(b))),
  conjugate: ({ q }) => wire(quat(q).conjugate()),
  norm: ({ q }) => ({ norm: quat(q).length() }),
  normalize: ({ q }) => wire(quat(q).normalize()),
  inverse: ({ q }) => wire(quat(q).invert()),
  divide_left: ({ a, b }) => wire(quat(a).invert().multiply(quat(b))),
  divide_right: ({ a, b }) => wire(quat(a).multiply(quat(b).invert())),
  dot: ({ a, b }) => ({ dot: quat(a).dot(quat(b)) }),
  rotate_vector: ({ q, v }) => ({ vector: vec(v).applyQuaternion(rot(q)).toArray() }),
  relative: ({ a, b }) => wire(rot(a).invert().multiply(rot(b))),
  angular_distance: ({ a, b, degrees }) => {
    const angle = rot(a).angleTo(rot(b));
    return { angle: degrees ? MathUtils.radToDeg(angle) : angle };
  },
  slerp: ({ q0, q1, t, shortest }) => {
    if (shortest === false) throw new Unsupported("three's slerp always takes the shortest path");
    return wire(new Quaternion().slerpQuaternions(rot(q0), rot(q1), t));
  },
  align_vectors: ({ a, b, weights }) => {
    if (weights !== undefined) throw new Unsupported("three's setFromUnitVectors takes no weights");
    if (a.length !== 1 || b.length !== 1) {
      throw new Unsupported("three aligns one pair of vectors (setFromUnitVectors), not a set");
    }
    const from = vec(b[0]).normalize();
    const to = vec(a[0]).normalize();
    const q = new Quaternion().setFromUnitVectors(from, to);
    // The residual of three's own rotation: |a - R b|, with three's vector arithmetic.
    const rssd = vec(a[0]).distanceTo(vec(b[0]).applyQuaternion(q));
    return { quaternion: wire(q).quaternion, rssd };
  },
  from_axis_angle: ({ axis, angle, degrees }) => {
    const rad = degrees ? MathUtils.degToRad(angle) : angle;
    return wire(new Quaternion().setFromAxisAngle(vec(axis).normalize(), rad));
  },
  from_matrix: ({ matrix: m, orthonormalize, tolerance }) => {
    noOption({ orthonormalize }, "orthonormalize");
    if (tolerance !== undefined) {
      throw new Unsupported("three has no tolerance option (it never checks the matrix)");
    }
    const m4 = new Matrix4().set(
      m[0][0], m[0][1], m[0][2], 0,
      m[1][0], m[1][1], m[1][2], 0,
      m[2][0], m[2][1], m[2][2], 0,
      0, 0, 0, 1,
    );
    return wire(new Quaternion().setFromRotationMatrix(m4));
  },
  to_matrix: ({ q }) => {
    const e = new Matrix4().makeRotationFromQuaternion(rot(q)).elements;
    return { matrix: [0, 1, 2].map((r) => [0, 1, 2].map((c) => e[c * 4 + r])) };
  },
  from_euler: ({ seq, angles, degrees }) => {
    const rad = degrees ? angles.map((a) => MathUtils.degToRad(a)) : angles;
    return wire(new Quaternion().setFromEuler(toEuler(seq, rad)));
  },
  to_euler: ({ q, seq, degrees }) => {
    const m = eulerOrder(seq);
    const e = new Euler().setFromQuaternion(rot(q), m.raw ? seq : m.order);
    let angles = m.raw ? [e.x, e.y, e.z] : [...m.order].map((axis) => e[axis.toLowerCase()]);
    if (m.reversed) angles.reverse();
    const gimbal_lock = gimbalLock(angles[1]);
    if (degrees) angles = angles.map((a) => MathUtils.radToDeg(a));
    return { angles, gimbal_lock };
  },
};

serve({ library: "three", version, language: "javascript", adapter: "0.1" }, handlers);
