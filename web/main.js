// The playground's wiring: one state object, the cards kept in sync through POST /v1/convert
// (the edited card → every representation), the 3-D view, slerp and the lecture examples.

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
  errors: new Map(), // where → ApiError, shown while any is set
  view: null,
  slerp: null,
};

function convertRequest(to, toLayout = state.layout) {
  const from = state.source;
  const body = { from, to, data: forms.read(from, wireNumber) };
  if (from === 'quaternion' || to === 'quaternion') {
    body.layout = state.layout;
    body.to_layout = toLayout;
  }
  if (from === 'euler' || to === 'euler') body.seq = state.seq;
  if (ANGLED.has(from) || ANGLED.has(to)) body.degrees = state.units === 'degrees';
  if (from === 'matrix') body.orthonormalize = state.orthonormalize;
  return body;
}

function showErrors() {
  const box = document.getElementById('error');
  const first = state.errors.values().next().value;
  box.hidden = !first;
  document.getElementById('error-code').textContent = first ? first.code : '';
  document.getElementById('error-detail').textContent = first ? first.detail : '';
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

async function sync() {
  const seqno = ++state.seqno;
  document.body.dataset.sync = 'busy';
  const requests = forms.REPS.map((to) => call('convert', convertRequest(to)));
  requests.push(call('convert', convertRequest('quaternion', 'wxyz')));
  const settled = await Promise.allSettled(requests);
  if (seqno !== state.seqno) return;
  const failed = settled.find((s) => s.status === 'rejected');
  if (failed) {
    setError('input', failed.reason);
    for (const rep of forms.REPS) forms.mark(rep, { source: rep === state.source, stale: rep !== state.source });
    document.body.dataset.sync = 'error';
    return;
  }
  clearError('input');
  const answers = Object.fromEntries(forms.REPS.map((rep, i) => [rep, settled[i].value]));
  for (const rep of forms.REPS) {
    if (rep !== state.source) forms.write(rep, answers[rep].data);
    forms.mark(rep, { source: rep === state.source, stale: false });
  }
  state.rotation = settled[forms.REPS.length].value.data;
  const lock = (answers.euler.gimbal_lock ?? []).includes(0);
  document.getElementById('gimbal-badge').hidden = !lock;
  document.getElementById('gimbal-flag').hidden = !lock;
  state.view.setBody(rows(answers.matrix.data));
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
  state.slerp = createSlerp(createView(slerpCanvas, { scale: 0.3 }), slerpCanvas, {
    current: () => state.rotation,
    onError: setError,
    onOk: clearError,
  });
  forms.type('quaternion', [1, 0, 0, 0]);
  sync();
  state.slerp.refresh();
}

start();
