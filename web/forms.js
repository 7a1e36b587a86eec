// The representation cards: one per representation, each a set of number fields. A card shows
// numbers rounded for reading but keeps the API's full-precision value beside each field
// (data-value), and sends that value back until the field is edited, so re-reading a card
// never loses precision.

export const REPS = ['quaternion', 'matrix', 'axis_angle', 'rotation_vector', 'euler', 'mrp'];

export const SEQUENCES = (() => {
  const orders = ['xyz', 'xzy', 'yxz', 'yzx', 'zxy', 'zyx', 'xyx', 'xzx', 'yxy', 'yzy', 'zxz', 'zyz'];
  return [...orders.map((s) => s.toUpperCase()), ...orders];
})();

const TITLES = {
  quaternion: 'Quaternion',
  matrix: 'Rotation matrix',
  axis_angle: 'Axis–angle',
  rotation_vector: 'Rotation vector',
  euler: 'Euler angles',
  mrp: 'MRP (modified Rodrigues)',
};

export function labels(rep, { layout, seq, units }) {
  const u = units === 'degrees' ? '°' : 'rad';
  switch (rep) {
    case 'quaternion':
      return layout.split('');
    case 'matrix':
      return ['r00', 'r01', 'r02', 'r10', 'r11', 'r12', 'r20', 'r21', 'r22'];
    case 'axis_angle':
      return ['axis x', 'axis y', 'axis z', `angle (${u})`];
    case 'rotation_vector':
      return [`x (${u})`, `y (${u})`, `z (${u})`];
    case 'euler':
      return seq.split('').map((a) => `${a} (${u})`);
    default:
      return ['p1', 'p2', 'p3'];
  }
}

export function format(n) {
  if (typeof n !== 'number') return String(n);
  if (Math.abs(n) < 5e-7) return '0';
  return String(Number(n.toFixed(6)));
}

function el(tag, attrs = {}, children = []) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'text') e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

// Builds every card into `container`. `onEdit(rep)` is called as the user types in a card;
// `onOption(name, value)` when a card's option (layout, sequence, orthonormalize) changes.
export function buildCards(container, opts, { onEdit, onOption }) {
  for (const rep of REPS) {
    const n = labels(rep, opts).length;
    // .fields is the size container its grid (.grid) is laid out by (style.css).
    const grid = el('div', { class: 'grid' });
    const fields = el('div', { class: `fields fields-${n === 9 ? 'matrix' : n}` }, [grid]);
    for (let i = 0; i < n; i++) {
      const input = el('input', {
        type: 'text',
        inputmode: 'decimal',
        autocomplete: 'off',
        spellcheck: 'false',
        id: `${rep}-${i}`,
        'data-index': String(i),
      });
      input.addEventListener('input', () => {
        delete input.dataset.value;
        onEdit(rep);
      });
      grid.append(el('label', { class: 'field' }, [el('span', { class: 'label' }), input]));
    }
    const head = el('div', { class: 'card-head' }, [el('h3', { text: TITLES[rep] })]);
    if (rep === 'quaternion') {
      const select = el('select', { id: 'layout', 'aria-label': 'quaternion layout' });
      for (const l of ['wxyz', 'xyzw']) select.append(el('option', { value: l, text: l }));
      select.addEventListener('change', () => onOption('layout', select.value));
      head.append(select);
    } else if (rep === 'euler') {
      const select = el('select', { id: 'seq', 'aria-label': 'Euler sequence' });
      const groups = [
        ['intrinsic (rotating axes)', SEQUENCES.slice(0, 12)],
        ['extrinsic (fixed axes)', SEQUENCES.slice(12)],
      ];
      for (const [name, seqs] of groups) {
        const g = el('optgroup', { label: name });
        for (const s of seqs) g.append(el('option', { value: s, text: s }));
        select.append(g);
      }
      select.value = opts.seq;
      select.addEventListener('change', () => onOption('seq', select.value));
      head.append(select, el('span', { id: 'gimbal-badge', class: 'badge', hidden: '', text: 'gimbal lock' }));
    } else if (rep === 'matrix') {
      const box = el('input', { type: 'checkbox', id: 'orthonormalize' });
      box.addEventListener('change', () => onOption('orthonormalize', box.checked));
      head.append(el('label', { class: 'check' }, [box, ' orthonormalize']));
    }
    const error = el('p', { class: 'card-error', id: `error-${rep}`, role: 'alert', hidden: '' }, [
      el('code', { class: 'code' }),
      el('span', { class: 'where' }),
      el('span', { class: 'detail' }),
    ]);
    container.append(el('div', { class: 'card', id: `card-${rep}`, 'data-rep': rep }, [head, fields, error]));
  }
  relabel(opts);
}

export function relabel(opts) {
  for (const rep of REPS) {
    const names = labels(rep, opts);
    document.querySelectorAll(`#card-${rep} .label`).forEach((span, i) => {
      span.textContent = names[i];
    });
  }
}

function inputs(rep) {
  return [...document.querySelectorAll(`#card-${rep} input[type=text]`)];
}

// The card's numbers as they go on the wire (see api.wireNumber): a field not edited since the
// API filled it sends the API's exact value.
export function read(rep, wireNumber) {
  return inputs(rep).map((i) => (i.dataset.value !== undefined ? Number(i.dataset.value) : wireNumber(i.value)));
}

export function write(rep, numbers) {
  inputs(rep).forEach((input, i) => {
    input.value = format(numbers[i]);
    input.dataset.value = String(numbers[i]);
    input.title = String(numbers[i]);
  });
}

// Typed text, as a user would type it: no API value behind it yet.
export function type(rep, texts) {
  inputs(rep).forEach((input, i) => {
    input.value = String(texts[i]);
    delete input.dataset.value;
    input.title = '';
  });
}

// Moves the fields' contents (text and API value alike) to new places: field i receives what
// field order[i] held. The quaternion card uses it when the layout changes.
export function permute(rep, order) {
  const fields = inputs(rep);
  const held = fields.map((i) => ({ text: i.value, full: i.dataset.value, title: i.title }));
  fields.forEach((input, i) => {
    const h = held[order[i]];
    input.value = h.text;
    if (h.full === undefined) delete input.dataset.value;
    else input.dataset.value = h.full;
    input.title = h.title;
  });
}

export function mark(rep, { source, stale }) {
  const card = document.getElementById(`card-${rep}`);
  card.classList.toggle('source', source);
  card.classList.toggle('stale', stale);
}

// The card's fields that the API's `field` names, as indices into the card: `q.x` (by layout),
// `matrix[1][2]`, `axis`, `angle`, `angles[1]`, ...; a bare array name is every field it fills,
// and a name the card does not hold (`seq`) none.
export function fieldIndices(rep, field, { layout }) {
  const m = /^([a-z_]+)(?:\.([wxyz]))?((?:\[\d+\])*)$/.exec(field ?? '');
  if (!m) return [];
  const [, name, part, brackets] = m;
  const idx = [...brackets.matchAll(/\d+/g)].map(Number);
  const all = (n) => Array.from({ length: n }, (_, i) => i);
  switch (`${rep}:${name}`) {
    case 'quaternion:q':
      return part ? [layout.indexOf(part)] : all(4);
    case 'matrix:matrix':
      if (idx.length === 2) return [3 * idx[0] + idx[1]];
      return idx.length === 1 ? [0, 1, 2].map((j) => 3 * idx[0] + j) : all(9);
    case 'axis_angle:axis':
      return idx.length ? [idx[0]] : all(3);
    case 'axis_angle:angle':
      return [3];
    case 'rotation_vector:rotation_vector':
    case 'euler:angles':
    case 'mrp:mrp':
      return idx.length ? [idx[0]] : all(3);
    default:
      return [];
  }
}

// Fills an error box (.code, .where, .detail) with an ApiError, or hides it for none.
export function renderError(box, e) {
  box.hidden = !e;
  box.querySelector('.code').textContent = e ? e.code : '';
  box.querySelector('.where').textContent = e && e.field ? e.field : '';
  box.querySelector('.detail').textContent = e ? e.detail : '';
}

// Shows an ApiError in the card it is about (null clears it): the API's code, the field it
// names and its detail, word for word; the named inputs are marked invalid.
export function showError(rep, e, opts) {
  renderError(document.getElementById(`error-${rep}`), e);
  const bad = new Set(e ? fieldIndices(rep, e.field, opts) : []);
  inputs(rep).forEach((input, i) => {
    if (bad.has(i)) input.setAttribute('aria-invalid', 'true');
    else input.removeAttribute('aria-invalid');
  });
}
