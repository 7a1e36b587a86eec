// The playground's wiring: one state object, the cards kept in sync through the single
// operations (the edited card's from_* to a quaternion, then every card's to_*), the 3-D view,
// slerp and the lecture examples.

import { call, wireNumber } from './api.js';
import * as forms from './forms.js';
import { createView } from './view.js';
import { createSlerp } from './slerp.js';
import { EXAMPLES } from './examples.js';

const ANGLED = new Set(['axis_angle', 'rotation_vector', 'euler']);

const state = {
  source: 'quaternion', // the card the user last typed in: every other card is computed from it
  units: 'degrees',
  layout: 'wxyz',
  seq: 'ZYX',
  orthonormalize: false,
  seqno: 0, // answers of an older edit are dropped
  timer: 0,
  rotation: null, // the current rotation as wxyz numbers (the API's), for slerp's "use current"
  errors: new Map(), // where (a card's rep, 'example', 'slerp') → ApiError, shown there while set
  view: null,
  slerp: null,
};

// The single operations behind the cards (docs/api.md, "Conversions"). A card other than the
// quaternion is read with its `from_*` operation; every card is then written from the
// quaternion with its `to_*` operation, the one a user of the API would call. These are the
// numbers `convert` gives too (docs/api.md: convert is to_Y(from_X(item))), but an error names
// the card's own field (`matrix[1][2]`, `angle`, `q.x`) and no batch item.
const FROM = {
  matrix: (d) => ['from_matrix', { matrix: rows(d), orthonormalize: state.orthonormalize }],
  axis_angle: (d) => ['from_axis_angle', { axis: d.slice(0, 3), angle: d[3], degrees: degrees() }],
  rotation_vector: (d) => ['from_rotation_vector', { rotation_vector: d, degrees: degrees() }],
  euler: (d) => ['from_euler', { seq: state.seq, angles: d, degrees: degrees() }],
  mrp: (d) => ['from_mrp', { mrp: d }],
};

const TO = {
  matrix: (q) => ['to_matrix', { q }, (a) => a.matrix.flat()],
  axis_angle: (q) => ['to_axis_angle', { q, degrees: degrees() }, (a) => [...a.axis, a.angle]],
  rotation_vector: (q) => ['to_rotation_vector', { q, degrees: degrees() }, (a) => a.rotation_vector],
  euler: (q) => ['to_euler', { q, seq: state.seq, degrees: degrees() }, (a) => a.angles],
  mrp: (q) => ['to_mrp', { q }, (a) => a.mrp],
};

function degrees() {
  return state.units === 'degrees';
}

// The quaternion card's numbers as the object {w, x, y, z}, whatever its layout.
function typedQuaternion() {
  const d = forms.read('quaternion', wireNumber);
  return Object.fromEntries('wxyz'.split('').map((c) => [c, d[state.layout.indexOf(c)]]));
}

function showErrors() {
  for (const rep of forms.REPS) forms.showError(rep, state.errors.get(rep) ?? null, state);
  for (const where of ['example', 'slerp']) {
    forms.renderError(document.getElementById(`error-${where}`), state.errors.get(where));
  }
}

function setError(where, e) {
  state.errors.set(where, e);
  showErrors();
}

function clearError(where) {
  state.errors.delete(where);
  showErrors();
}

function rows(d) {
  return [d.slice(0, 3), d.slice(3, 6), d.slice(6, 9)];
}

// From the source card to the rotation (q, wxyz object) and every card's numbers.
async function compute(source) {
  let q;
  let rotation;
  if (source === 'quaternion') {
    q = typedQuaternion();
    // The rotation itself, for slerp's "use current": the typed quaternion normalised.
    rotation = call('normalize', { q }).then((a) => a.quaternion);
  } else {
    const [op, body] = FROM[source](forms.read(source, wireNumber));
    q = (await call(op, body)).quaternion;
    rotation = Promise.resolve(q);
  }
  const reps = Object.keys(TO);
  const settled = await Promise.allSettled([
    ...reps.map((rep) => {
      const [op, body, numbers] = TO[rep](q);
      return call(op, body).then((a) => ({ numbers: numbers(a), gimbal_lock: a.gimbal_lock }));
    }),
    rotation,
  ]);
  // The first failure in the order above, not the first to arrive: the same input always shows
  // the same error (for a typed quaternion, to_matrix's).
  const failed = settled.find((s) => s.status === 'rejected');
  if (failed) throw failed.reason;
  const answers = settled.map((s) => s.value);
  const out = Object.fromEntries(reps.map((rep, i) => [rep, answers[i]]));
  const wxyz = answers[reps.length];
  out.quaternion = { numbers: state.layout.split('').map((c) => q[c]) };
  return { out, rotation: ['w', 'x', 'y', 'z'].map((c) => wxyz[c]) };
}

async function sync() {
  const seqno = ++state.seqno;
  const source = state.source;
  document.body.dataset.sync = 'busy';
  let result;
  try {
    result = await compute(source);
  } catch (e) {
    if (seqno !== state.seqno) return;
    for (const rep of forms.REPS) state.errors.delete(rep);
    setError(source, e);
    for (const rep of forms.REPS) forms.mark(rep, { source: rep === source, stale: rep !== source });
    document.body.dataset.sync = 'error';
    return;
  }
  if (seqno !== state.seqno) return;
  for (const rep of forms.REPS) state.errors.delete(rep);
  showErrors();
  const { out, rotation } = result;
  for (const rep of forms.REPS) {
    if (rep !== source) forms.write(rep, out[rep].numbers);
    forms.mark(rep, { source: rep === source, stale: false });
  }
  state.rotation = rotation;
  const lock = out.euler.gimbal_lock === true;
  document.getElementById('gimbal-badge').hidden = !lock;
  document.getElementById('gimbal-flag').hidden = !lock;
  state.view.setBody(rows(out.matrix.numbers));
  document.body.dataset.sync = 'done';
}

function edited(rep) {
  state.source = rep;
  state.seqno++; // an answer still in flight is for older text
  document.body.dataset.sync = 'busy';
  clearTimeout(state.timer);
  // Long enough that a number typed in one go ("-0.3") is not sent half-typed ("-").
  state.timer = setTimeout(sync, 250);
}

// The options change what the numbers of some cards mean; where they change the source card's
// meaning, the quaternion card (which holds the API's exact value) becomes the source instead.
function option(name, value) {
  if (name === 'layout') {
    // The numbers move with their names (w stays w), so the rotation is unchanged.
    forms.permute('quaternion', value.split('').map((c) => state.layout.indexOf(c)));
    state.layout = value;
  } else if (name === 'seq') {
    state.seq = value;
    if (state.source === 'euler') state.source = 'quaternion';
  } else if (name === 'units') {
    state.units = value;
    if (ANGLED.has(state.source)) state.source = 'quaternion';
  } else if (name === 'orthonormalize') {
    state.orthonormalize = value;
  }
  forms.relabel(state);
  sync();
}

async function runExample(ex) {
  document.body.dataset.sync = 'busy';
  try {
    const what = await ex.run();
    clearError('example');
    document.getElementById('example-note').textContent = ex.note;
    if (what.slerp) {
      state.slerp.set(...what.slerp);
      document.body.dataset.sync = 'done';
      return;
    }
    if (what.units && what.units !== state.units) {
      document.getElementById('units').value = what.units;
      state.units = what.units;
      forms.relabel(state);
    }
    let values = what.values;
    if (what.rep === 'quaternion' && state.layout === 'xyzw') values = [...values.slice(1), values[0]];
    forms.write(what.rep, values);
    state.source = what.rep;
    await sync();
  } catch (e) {
    setError('example', e);
    document.body.dataset.sync = 'error';
  }
}

function start() {
  forms.buildCards(document.getElementById('cards'), state, { onEdit: edited, onOption: option });
  document.getElementById('units').addEventListener('change', (e) => option('units', e.target.value));
  const buttons = document.getElementById('example-buttons');
  for (const ex of EXAMPLES) {
    const b = document.createElement('button');
    b.type = 'button';
    b.id = `example-${ex.id}`;
    b.textContent = ex.label;
    b.addEventListener('click', () => runExample(ex));
    buttons.append(b);
  }
  state.view = createView(document.getElementById('view'));
  const slerpCanvas = document.getElementById('slerp-view');
  state.slerp = createSlerp(createView(slerpCanvas, { scale: 0.34 }), slerpCanvas, {
    current: () => state.rotation,
    onError: setError,
    onOk: clearError,
  });
  forms.type('quaternion', [1, 0, 0, 0]);
  sync();
  state.slerp.refresh();
}

start();
