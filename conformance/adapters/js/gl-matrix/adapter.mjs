// versor conformance adapter for gl-matrix (quat, vec3, vec4, mat3).
//
// gl-matrix stores quaternions as [x, y, z, w] and matrices column-major; quat.fromEuler takes
// degrees by axis (x, y, z) and an intrinsic order. Its default array type is Float32Array: the
// adapter switches it to plain Array (f64) with glMatrix.setMatrixArrayType, the library's own
// setting for double precision, and passes plain arrays everywhere. Quaternions used as
// rotations go through quat.normalize first, as the contract normalises them.

import { readFileSync } from "node:fs";
import { glMatrix, mat3, quat, vec3, vec4 } from "gl-matrix";
import {
  compose, eulerOrder, rotateVectors, serve, Unsupported,
} from "../_shared/protocol.mjs";

glMatrix.setMatrixArrayType(Array);

const version = JSON.parse(
  readFileSync(new URL("../node_modules/gl-matrix/package.json", import.meta.url)),
).version;

const q4 = (q) => [q.x, q.y, q.z, q.w];
const rot = (q) => quat.normalize([0, 0, 0, 0], q4(q));
const wire = (q) => ({ quaternion: { w: q[3], x: q[0], y: q[1], z: q[2] } });
const out4 = () => [0, 0, 0, 0];

const handlers = {
  compose: (args) => compose(args, (a, b) => wire(quat.multiply(out4(), q4(a), q4(b))).quaternion),
  rotate_vectors: (args) => rotateVectors(args, (q, v) => vec3.transformQuat([0, 0, 0], v, rot(q))),
  add: ({ a, b }) => wire(quat.add(out4(), q4(a), q4(b))),
  // quat has no subtract; a quaternion is a vec4 to gl-matrix (quat.add is vec4.add).
  subtract: ({ a, b }) => wire(vec4.subtract(out4(), q4(a), q4(b))),
  multiply: ({ a, b }) => wire(quat.multiply(out4(), q4(a), q4(b))),
  conjugate: ({ q }) => wire(quat.conjugate(out4(), q4(q))),
  norm: ({ q }) => ({ norm: quat.length(q4(q)) }),
  normalize: ({ q }) => wire(quat.normalize(out4(), q4(q))),
  inverse: ({ q }) => wire(quat.invert(out4(), q4(q))),
  divide_left: ({ a, b }) => wire(quat.multiply(out4(), quat.invert(out4(), q4(a)), q4(b))),
  divide_right: ({ a, b }) => wire(quat.multiply(out4(), q4(a), quat.invert(out4(), q4(b)))),
  dot: ({ a, b }) => ({ dot: quat.dot(q4(a), q4(b)) }),
  exp: ({ q }) => wire(quat.exp(out4(), q4(q))),
  log: ({ q }) => wire(quat.ln(out4(), q4(q))),
  power: ({ q, t }) => wire(quat.pow(out4(), q4(q), t)),
  rotate_vector: ({ q, v }) => ({ vector: vec3.transformQuat([0, 0, 0], v, rot(q)) }),
  relative: ({ a, b }) => wire(quat.multiply(out4(), quat.invert(out4(), rot(a)), rot(b))),
  angular_distance: ({ a, b, degrees }) => {
    const angle = quat.getAngle(rot(a), rot(b));
    return { angle: degrees ? glMatrix.toDegree(angle) : angle };
  },
  slerp: ({ q0, q1, t, shortest }) => {
    if (shortest === false) {
      throw new Unsupported("gl-matrix's slerp always takes the shortest path");
    }
    return wire(quat.slerp(out4(), rot(q0), rot(q1), t));
  },
  align_vectors: ({ a, b, weights }) => {
    if (weights !== undefined) throw new Unsupported("gl-matrix's rotationTo takes no weights");
    if (a.length !== 1 || b.length !== 1) {
      throw new Unsupported("gl-matrix aligns one pair of unit vectors (rotationTo), not a set");
    }
    const from = vec3.normalize([0, 0, 0], b[0]);
    const to = vec3.normalize([0, 0, 0], a[0]);
    const q = quat.rotationTo(out4(), from, to);
    // The residual of gl-matrix's own rotation: |a - R b|, with gl-matrix's vector arithmetic.
    const rssd = vec3.distance(a[0], vec3.transformQuat([0, 0, 0], b[0], q));
    return { quaternion: wire(q).quaternion, rssd };
  },
  from_axis_angle: ({ axis, angle, degrees }) => {
    const rad = degrees ? glMatrix.toRadian(angle) : angle;
    return wire(quat.setAxisAngle(out4(), vec3.normalize([0, 0, 0], axis), rad));
  },
  to_axis_angle: ({ q, degrees }) => {
    const axis = [0, 0, 0];
    const angle = quat.getAxisAngle(axis, rot(q));
    return { axis, angle: degrees ? glMatrix.toDegree(angle) : angle };
  },
  from_matrix: ({ matrix: m, orthonormalize, tolerance }) => {
    if (orthonormalize) throw new Unsupported("gl-matrix has no orthonormalize option");
    if (tolerance !== undefined) {
      throw new Unsupported("gl-matrix has no tolerance option (it never checks the matrix)");
    }
    // column-major: element (r, c) at c * 3 + r
    const cm = [0, 1, 2].flatMap((c) => [0, 1, 2].map((r) => m[r][c]));
    return wire(quat.fromMat3(out4(), cm));
  },
  to_matrix: ({ q }) => {
    const e = mat3.fromQuat([0, 0, 0, 0, 0, 0, 0, 0, 0], rot(q));
    return { matrix: [0, 1, 2].map((r) => [0, 1, 2].map((c) => e[c * 3 + r])) };
  },
  from_euler: ({ seq, angles, degrees }) => {
    const deg = degrees ? angles : angles.map((a) => glMatrix.toDegree(a));
    const m = eulerOrder(seq);
    if (m.raw) {
      // Not a versor sequence: handed to gl-matrix as it is, which refuses unknown orders.
      try {
        return wire(quat.fromEuler(out4(), deg[0], deg[1], deg[2], seq));
      } catch (e) {
        if (/^Unknown angle order/.test(e.message)) {
          return { error: "invalid_euler_sequence", detail: e.message };
        }
        throw e;
      }
    }
    const inOrder = m.reversed ? [...deg].reverse() : deg;
    const byAxis = {};
    [...m.order].forEach((axis, i) => {
      byAxis[axis] = inOrder[i];
    });
    // gl-matrix writes its intrinsic orders in lower case ("zyx" = Rz·Ry·Rx)
    const order = m.order.toLowerCase();
    return wire(quat.fromEuler(out4(), byAxis.X, byAxis.Y, byAxis.Z, order));
  },
};

serve({ library: "gl-matrix", version, language: "javascript", adapter: "0.1" }, handlers);
