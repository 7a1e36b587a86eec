// The lecture's worked examples, one click each. Each gives what to type into which card; the
// products and the relative orientation are asked of the API, never multiplied here.

import { call } from './api.js';

const QA = { w: 1, x: 1, y: 0, z: 0 };
// −2√3 as the lecture's f64 input (vectors/lecture.json uses the same number).
const QB = { w: 2, x: 0, y: -3.4641016151377544, z: 0 };

const wxyz = (q) => [q.w, q.x, q.y, q.z];

export const EXAMPLES = [
  {
    id: 'rx90',
    label: 'Rx 90°',
    note: 'A rotation about x by 90°: axis [1, 0, 0], angle 90°.',
    run: async () => ({ rep: 'axis_angle', units: 'degrees', values: [1, 0, 0, 90] }),
  },
  {
    id: 'ry-120',
    label: 'Ry −120°',
    note: 'A rotation about y by −120°: axis [0, 1, 0], angle −120°.',
    run: async () => ({ rep: 'axis_angle', units: 'degrees', values: [0, 1, 0, -120] }),
  },
  {
    id: 'qa',
    label: 'qa',
    note: 'qa = 1 + i (not unit: as a rotation it is normalised first).',
    run: async () => ({ rep: 'quaternion', values: wxyz(QA) }),
  },
  {
    id: 'qb',
    label: 'qb',
    note: 'qb = 2 − 2√3 j (|qb| = 4).',
    run: async () => ({ rep: 'quaternion', values: wxyz(QB) }),
  },
  {
    id: 'qa-qb',
    label: 'qa·qb',
    note: 'The Hamilton product qa·qb (POST /v1/multiply): as rotations, qb first.',
    run: async () => ({ rep: 'quaternion', values: wxyz((await call('multiply', { a: QA, b: QB })).quaternion) }),
  },
  {
    id: 'qb-qa',
    label: 'qb·qa',
    note: 'The product the other way, qb·qa (POST /v1/multiply): not the same.',
    run: async () => ({ rep: 'quaternion', values: wxyz((await call('multiply', { a: QB, b: QA })).quaternion) }),
  },
  {
    id: 'relative',
    label: 'relative(qa, qb)',
    note: 'The relative orientation q̂a⁻¹·q̂b (POST /v1/relative): what takes frame a to frame b.',
    run: async () => ({ rep: 'quaternion', values: wxyz((await call('relative', { a: QA, b: QB })).quaternion) }),
  },
  {
    id: 'slerp-qa-qb',
    label: 'slerp qa → qb',
    note: 'Slerp from qa to qb (both normalised by the API).',
    run: async () => ({ slerp: [wxyz(QA), wxyz(QB)] }),
  },
];
