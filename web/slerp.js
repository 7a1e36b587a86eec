// Slerp between two rotations: q0 and q1 typed as quaternions (wxyz), a slider for t, an
// animation, and the path traced by the body axes. The samples of the path and the rotation at
// t are all answers of POST /v1/slerp; the matrix at t comes from POST /v1/to_matrix, the 25
// of the path from one POST /v1/convert (a batch: these are the API's own quaternions).

import { call, quat, wireNumber } from './api.js';
import { format } from './forms.js';

const SAMPLES = 24;

// One end's row: its tag and "use current" above, the four fields (laid out like a card's,
// style.css) below.
function quatRow(container, id, initial) {
  const grid = document.createElement('div');
  grid.className = 'grid';
  const fields = document.createElement('div');
  fields.className = 'fields fields-4';
  fields.append(grid);
  const inputs = 'wxyz'.split('').map((name, i) => {
    const input = document.createElement('input');
    input.type = 'text';
    input.inputMode = 'decimal';
    input.id = `${id}-${i}`;
    input.value = String(initial[i]);
    input.setAttribute('aria-label', `${id} ${name}`);
    const label = document.createElement('label');
    label.className = 'field';
    const span = document.createElement('span');
    span.className = 'label';
    span.textContent = name;
    label.append(span, input);
    grid.append(label);
    return input;
  });
  const use = document.createElement('button');
  use.type = 'button';
  use.id = `${id}-use`;
  use.textContent = 'use current';
  container.querySelector('.slerp-end-head').append(use);
  container.append(fields);
  return { inputs, use };
}

function wxyz(q) {
  return [q.w, q.x, q.y, q.z];
}

async function matrices(quaternions) {
  const answer = await call('convert', {
    from: 'quaternion',
    to: 'matrix',
    data: quaternions.flatMap(wxyz),
  });
  const ms = [];
  for (let i = 0; i < answer.data.length; i += 9) {
    const d = answer.data.slice(i, i + 9);
    ms.push([d.slice(0, 3), d.slice(3, 6), d.slice(6, 9)]);
  }
  return ms;
}

// `current()` gives the playground's rotation as typed-ready wxyz numbers (from the API);
// `onError(e)` shows an API error; `onOk()` clears it.
export function createSlerp(view, canvas, { current, onError, onOk }) {
  const rows = {
    q0: quatRow(document.getElementById('slerp-q0'), 'slerp-q0', [1, 0, 0, 0]),
    q1: quatRow(document.getElementById('slerp-q1'), 'slerp-q1', [0.5, 0.5, 0.5, 0.5]),
  };
  const slider = document.getElementById('slerp-t');
  const tOut = document.getElementById('slerp-t-value');
  const result = document.getElementById('slerp-result');
  const play = document.getElementById('slerp-play');
  const state = { busy: false, pending: false, playing: false, direction: 1, last: 0, t: 0, epoch: 0 };

  const ends = () => ({
    q0: quat(rows.q0.inputs.map((i) => wireNumber(i.value))),
    q1: quat(rows.q1.inputs.map((i) => wireNumber(i.value))),
  });

  async function refreshPath() {
    const epoch = ++state.epoch;
    try {
      const { q0, q1 } = ends();
      const ts = Array.from({ length: SAMPLES + 1 }, (_, i) => i / SAMPLES);
      const qs = await Promise.all(ts.map((t) => call('slerp', { q0, q1, t }).then((a) => a.quaternion)));
      const ms = await matrices(qs);
      if (epoch !== state.epoch) return;
      view.setGhosts([ms[0], ms[ms.length - 1]]);
      view.setTrace(ms);
      canvas.dataset.samples = String(ms.length);
      onOk('slerp');
    } catch (e) {
      if (epoch === state.epoch) onError('slerp', e);
    }
  }

  // One request at a time: while one is in flight, only the latest t is remembered.
  async function refreshT() {
    if (state.busy) {
      state.pending = true;
      return;
    }
    state.busy = true;
    result.dataset.state = 'busy';
    const t = Number(slider.value);
    tOut.value = t.toFixed(2);
    try {
      const { q0, q1 } = ends();
      const { quaternion } = await call('slerp', { q0, q1, t });
      const m = (await call('to_matrix', { q: quaternion })).matrix;
      result.replaceChildren(
        ...wxyz(quaternion).map((v, i) => {
          const span = document.createElement('span');
          span.className = 'num';
          span.dataset.name = 'wxyz'[i];
          span.dataset.value = String(v);
          span.title = String(v);
          span.textContent = format(v);
          return span;
        }),
      );
      result.dataset.t = String(t);
      view.setBody(m);
      onOk('slerp');
    } catch (e) {
      onError('slerp', e);
    } finally {
      state.busy = false;
      if (state.pending) {
        state.pending = false;
        refreshT();
      } else {
        result.dataset.state = 'done';
      }
    }
  }

  function changed() {
    refreshPath();
    refreshT();
  }

  for (const row of Object.values(rows)) {
    row.inputs.forEach((i) => i.addEventListener('input', changed));
    row.use.addEventListener('click', () => {
      const q = current();
      if (!q) return;
      row.inputs.forEach((input, i) => {
        input.value = String(q[i]);
      });
      changed();
    });
  }
  slider.addEventListener('input', refreshT);

  function step(now) {
    if (!state.playing) return;
    const dt = Math.min(0.05, (now - state.last) / 1000);
    state.last = now;
    // The animation keeps its own t: the slider snaps to its 0.01 step, and at a high frame
    // rate one frame's advance is under half a step, so reading t back from the slider would
    // round every advance away and the animation would never move.
    let t = state.t + state.direction * dt * 0.5;
    if (t >= 1 || t <= 0) {
      state.direction = -state.direction;
      t = Math.max(0, Math.min(1, t));
    }
    state.t = t;
    slider.value = String(t);
    refreshT();
    requestAnimationFrame(step);
  }
  play.addEventListener('click', () => {
    state.playing = !state.playing;
    play.textContent = state.playing ? 'Pause' : 'Play';
    play.setAttribute('aria-pressed', String(state.playing));
    if (state.playing) {
      state.last = performance.now();
      state.t = Number(slider.value);
      requestAnimationFrame(step);
    }
  });

  return {
    set(q0, q1) {
      rows.q0.inputs.forEach((input, i) => {
        input.value = String(q0[i]);
      });
      rows.q1.inputs.forEach((input, i) => {
        input.value = String(q1[i]);
      });
      changed();
    },
    refresh: changed,
  };
}
