// The 3-D view, drawn by hand on a 2-D canvas: the reference frame (grey, dashed), a body frame
// and a small model rotated by the matrix the API returned, optional ghost bodies and traced
// paths (slerp). The only arithmetic here is drawing: applying the API's matrix to the model's
// vertices and projecting them for an orbiting camera.

const AXIS_COLOURS = ['#d63c3c', '#2f9e44', '#2f6fd6'];

// The model: a box longer along body x, with a fin on +z, so every orientation reads uniquely.
const BOX = (() => {
  const [a, b, c] = [0.6, 0.3, 0.12];
  const v = [];
  for (const x of [-a, a]) for (const y of [-b, b]) for (const z of [-c, c]) v.push([x, y, z]);
  return v;
})();
const BOX_FACES = [
  { idx: [4, 5, 7, 6], tint: '#f3b6b6' }, // +x: the nose
  { idx: [0, 2, 3, 1], tint: '#cfd4dc' },
  { idx: [2, 6, 7, 3], tint: '#bfe3c6' }, // +y
  { idx: [0, 1, 5, 4], tint: '#cfd4dc' },
  { idx: [1, 3, 7, 5], tint: '#bcd0f3' }, // +z: the top
  { idx: [0, 4, 6, 2], tint: '#cfd4dc' },
];
const FIN = [[-0.56, 0, 0.12], [-0.18, 0, 0.12], [-0.52, 0, 0.45]];

function apply(m, [x, y, z]) {
  return [
    m[0][0] * x + m[0][1] * y + m[0][2] * z,
    m[1][0] * x + m[1][1] * y + m[1][2] * z,
    m[2][0] * x + m[2][1] * y + m[2][2] * z,
  ];
}

export function createView(canvas, { scale = 0.34 } = {}) {
  const ctx = canvas.getContext('2d');
  const view = { dpr: 1, yaw: -0.6, pitch: 0.35, body: null, ghosts: [], paths: [] };

  // Camera: orbit about the world z axis (yaw) then tilt (pitch); z is up on screen.
  function project(p) {
    const cy = Math.cos(view.yaw);
    const sy = Math.sin(view.yaw);
    const x1 = cy * p[0] - sy * p[1];
    const y1 = sy * p[0] + cy * p[1];
    const cp = Math.cos(view.pitch);
    const sp = Math.sin(view.pitch);
    const depth = cp * y1 - sp * p[2];
    const up = sp * y1 + cp * p[2];
    const w = canvas.width;
    const h = canvas.height;
    const s = (Math.min(w, h) * scale * 4) / (4 + depth);
    return { x: w / 2 + s * x1, y: h / 2 - s * up, depth };
  }

  function line(a, b, colour, width, dash = []) {
    const p = project(a);
    const q = project(b);
    ctx.strokeStyle = colour;
    ctx.lineWidth = width * view.dpr;
    ctx.setLineDash(dash);
    ctx.beginPath();
    ctx.moveTo(p.x, p.y);
    ctx.lineTo(q.x, q.y);
    ctx.stroke();
    ctx.setLineDash([]);
  }

  function label(at, text, colour) {
    const p = project(at);
    ctx.fillStyle = colour;
    ctx.font = `600 ${13 * view.dpr}px system-ui, sans-serif`;
    ctx.fillText(text, p.x + 3 * view.dpr, p.y - 3 * view.dpr);
  }

  function frame(m, { colours, width, dash, suffix }) {
    for (let i = 0; i < 3; i++) {
      const tip = [0, 0, 0];
      tip[i] = 1.25;
      const end = m ? apply(m, tip) : tip;
      line([0, 0, 0], end, colours[i], width, dash);
      label(end, 'xyz'[i] + suffix, colours[i]);
    }
  }

  function model(m, alpha) {
    const verts = BOX.map((v) => apply(m, v));
    const polys = BOX_FACES.map((f) => ({ pts: f.idx.map((i) => verts[i]), tint: f.tint }));
    polys.push({ pts: FIN.map((v) => apply(m, v)), tint: '#9aa5b5' });
    // Painter's order: farthest first, by the mean depth of each polygon.
    const depth = (f) => f.pts.reduce((s, p) => s + project(p).depth, 0) / f.pts.length;
    const faces = polys.map((f) => ({ ...f, depth: depth(f) })).sort((a, b) => b.depth - a.depth);
    ctx.globalAlpha = alpha;
    for (const f of faces) {
      ctx.beginPath();
      f.pts.forEach((p, i) => {
        const q = project(p);
        if (i === 0) ctx.moveTo(q.x, q.y);
        else ctx.lineTo(q.x, q.y);
      });
      ctx.closePath();
      ctx.fillStyle = f.tint;
      ctx.fill();
      ctx.strokeStyle = '#4a5262';
      ctx.lineWidth = view.dpr;
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }

  function draw() {
    const dpr = window.devicePixelRatio || 1;
    const rect = canvas.getBoundingClientRect();
    if (rect.width > 0) {
      const w = Math.round(rect.width * dpr);
      const h = Math.round(rect.height * dpr);
      if (canvas.width !== w || canvas.height !== h) {
        canvas.width = w;
        canvas.height = h;
      }
    }
    view.dpr = dpr;
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    frame(null, { colours: ['#8a94a6', '#8a94a6', '#8a94a6'], width: 1.5, dash: [5, 4], suffix: '' });
    for (const g of view.ghosts) model(g, 0.25);
    for (const path of view.paths) {
      ctx.strokeStyle = path.colour;
      ctx.lineWidth = 2 * view.dpr;
      ctx.beginPath();
      path.points.forEach((pt, i) => {
        const q = project(pt);
        if (i === 0) ctx.moveTo(q.x, q.y);
        else ctx.lineTo(q.x, q.y);
      });
      ctx.stroke();
    }
    if (view.body) {
      model(view.body, 0.92);
      frame(view.body, { colours: AXIS_COLOURS, width: 3, dash: [], suffix: '′' });
    }
  }

  let drag = null;
  canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    view.yaw -= (e.clientX - drag.x) * 0.01;
    view.pitch = Math.max(-1.5, Math.min(1.5, view.pitch + (e.clientY - drag.y) * 0.01));
    drag = { x: e.clientX, y: e.clientY };
    draw();
  });
  const end = () => {
    drag = null;
  };
  canvas.addEventListener('pointerup', end);
  canvas.addEventListener('pointercancel', end);
  // The layout sizes the canvas (style.css): the view stretches with the cards beside it, so
  // it is redrawn whenever its box changes, not only when the window does.
  new ResizeObserver(() => draw()).observe(canvas);

  return {
    // m: the 3x3 row-major matrix from the API, or null for none.
    setBody(m) {
      view.body = m;
      draw();
    },
    setGhosts(ms) {
      view.ghosts = ms;
      draw();
    },
    // Paths of the body axes' tips through a list of matrices (the slerp samples).
    setTrace(ms) {
      view.paths = [0, 1, 2].map((i) => ({
        colour: AXIS_COLOURS[i],
        points: ms.map((m) => {
          const tip = [0, 0, 0];
          tip[i] = 1.25;
          return apply(m, tip);
        }),
      }));
      draw();
    },
    draw,
  };
}
