// The web viewer page: draws the workcell from the virtual camera.
//
// Messages (see the crate's wire module): one `scene` on connect, then
// `update`s with the camera, object poses and supervisor states. Drawing is
// a small software z-buffer over back-face-culled, near-clipped triangles:
// "solid" fills each with its object colour lit along the optic axis; "wire"
// fills the depth buffer only and then draws the face edges where no nearer
// surface hides them (hidden-line wireframe). Objects may interpenetrate
// (a peg in its hole) and still be drawn right.
"use strict";
(function () {
  const BG = [30, 34, 38];
  const NEAR = 0.01; // m: the near clipping plane
  const IDENTITY = { r: [1, 0, 0, 0, 1, 0, 0, 0, 1], t: [0, 0, 0] };

  const params = new URLSearchParams(window.location.search);
  const view = {
    objects: [],
    poses: new Map(),
    camera: null,
    states: [],
    updates: 0,
    time: null,
    mode: params.get("mode") === "wire" ? "wire" : "solid",
    drawn: 0,
  };

  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");

  function finiteArray(a, n) {
    return Array.isArray(a) && a.length === n && a.every(Number.isFinite);
  }

  function validPose(p) {
    return p && finiteArray(p.r, 9) && finiteArray(p.t, 3);
  }

  // world = R v + t
  function apply(p, v) {
    const r = p.r, t = p.t;
    return [
      r[0] * v[0] + r[1] * v[1] + r[2] * v[2] + t[0],
      r[3] * v[0] + r[4] * v[1] + r[5] * v[2] + t[1],
      r[6] * v[0] + r[7] * v[1] + r[8] * v[2] + t[2],
    ];
  }

  // camera = R^T (world - t), for the world-from-camera pose p
  function applyInverse(p, w) {
    const r = p.r;
    const d = [w[0] - p.t[0], w[1] - p.t[1], w[2] - p.t[2]];
    return [
      r[0] * d[0] + r[3] * d[1] + r[6] * d[2],
      r[1] * d[0] + r[4] * d[1] + r[7] * d[2],
      r[2] * d[0] + r[5] * d[1] + r[8] * d[2],
    ];
  }

  function newell(pts) {
    const n = [0, 0, 0];
    for (let i = 0; i < pts.length; i++) {
      const a = pts[i], b = pts[(i + 1) % pts.length];
      n[0] += (a[1] - b[1]) * (a[2] + b[2]);
      n[1] += (a[2] - b[2]) * (a[0] + b[0]);
      n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    return n;
  }

  function mean(pts) {
    const c = [0, 0, 0];
    for (const p of pts) { c[0] += p[0]; c[1] += p[1]; c[2] += p[2]; }
    return c.map((x) => x / pts.length);
  }

  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const norm = (a) => Math.sqrt(dot(a, a));

  // Sutherland-Hodgman against z >= NEAR (camera frame).
  function clipNear(pts) {
    const out = [];
    for (let i = 0; i < pts.length; i++) {
      const a = pts[i], b = pts[(i + 1) % pts.length];
      const ain = a[2] >= NEAR, bin = b[2] >= NEAR;
      if (ain) out.push(a);
      if (ain !== bin) {
        const s = (NEAR - a[2]) / (b[2] - a[2]);
        out.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), NEAR]);
      }
    }
    return out;
  }

  // Colours as 32-bit pixels in the canvas's RGBA byte order.
  const littleEndian = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;
  function pixel(c, k) {
    const f = (x) => Math.max(0, Math.min(255, Math.round(x * k)));
    const [r, g, b] = [f(c[0]), f(c[1]), f(c[2])];
    return littleEndian
      ? ((255 << 24) | (b << 16) | (g << 8) | r) >>> 0
      : ((r << 24) | (g << 16) | (b << 8) | 255) >>> 0;
  }
  const BG_PIXEL = pixel(BG, 1);

  // The frame buffers, kept while the canvas size stays.
  const fb = { w: 0, h: 0, image: null, px: null, depth: null, owner: null };
  function buffers(w, h) {
    if (fb.w !== w || fb.h !== h) {
      fb.w = w;
      fb.h = h;
      fb.image = ctx.createImageData(w, h);
      fb.px = new Uint32Array(fb.image.data.buffer);
      fb.depth = new Float32Array(w * h);
      fb.owner = new Int32Array(w * h);
    }
    fb.px.fill(BG_PIXEL);
    fb.depth.fill(0); // 1/z: 0 is infinitely far
    fb.owner.fill(-1); // which face (scene-wide index) a pixel shows
    return fb;
  }

  // One triangle [x, y, 1/z] x 3 into the buffers (nearest wins). 1/z is
  // affine in screen coordinates, so interpolating it is exact.
  function fillTriangle(b, a, c, d, colour, face) {
    const area = (c[0] - a[0]) * (d[1] - a[1]) - (c[1] - a[1]) * (d[0] - a[0]);
    if (!(Math.abs(area) > 1e-9)) return 0;
    const x0 = Math.max(0, Math.floor(Math.min(a[0], c[0], d[0])));
    const x1 = Math.min(b.w - 1, Math.ceil(Math.max(a[0], c[0], d[0])));
    const y0 = Math.max(0, Math.floor(Math.min(a[1], c[1], d[1])));
    const y1 = Math.min(b.h - 1, Math.ceil(Math.max(a[1], c[1], d[1])));
    const s = area > 0 ? 1 : -1;
    // Pixels on a shared edge must not fall between both triangles.
    const eps = -1e-7 * Math.abs(area);
    let n = 0;
    for (let y = y0; y <= y1; y++) {
      const py = y + 0.5;
      for (let x = x0; x <= x1; x++) {
        const px = x + 0.5;
        const w0 = s * ((d[0] - c[0]) * (py - c[1]) - (d[1] - c[1]) * (px - c[0]));
        const w1 = s * ((a[0] - d[0]) * (py - d[1]) - (a[1] - d[1]) * (px - d[0]));
        const w2 = s * ((c[0] - a[0]) * (py - a[1]) - (c[1] - a[1]) * (px - a[0]));
        if (w0 < eps || w1 < eps || w2 < eps) continue;
        const iz = (w0 * a[2] + w1 * c[2] + w2 * d[2]) / (s * area);
        const i = y * b.w + x;
        if (iz > b.depth[i]) {
          b.depth[i] = iz;
          b.px[i] = colour;
          b.owner[i] = face;
          n++;
        }
      }
    }
    return n;
  }

  // Hidden-line test: a line pixel shows where it lies on one of the edge's
  // own faces, or where nothing nearer covers it (a small bias for depth
  // rounding).
  const LINE_BIAS = 1e-4;
  function lineVisible(b, i, iz, faces) {
    return faces.includes(b.owner[i]) || iz * (1 + LINE_BIAS) >= b.depth[i];
  }

  // A segment [x, y, 1/z] x 2, two pixels wide, where not hidden. Pixels are
  // collected first, so the line does not hide itself.
  function drawLine(b, p, q, colour, faces, out) {
    const steps = Math.ceil(Math.max(Math.abs(q[0] - p[0]), Math.abs(q[1] - p[1])));
    if (!(steps < 1e5)) return; // not finite, or absurdly long
    for (let k = 0; k <= steps; k++) {
      const t = steps === 0 ? 0 : k / steps;
      const x = Math.floor(p[0] + t * (q[0] - p[0]));
      const y = Math.floor(p[1] + t * (q[1] - p[1]));
      const iz = p[2] + t * (q[2] - p[2]);
      for (const [dx, dy] of [[0, 0], [1, 0], [0, 1]]) {
        const xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= b.w || yy >= b.h) continue;
        const i = yy * b.w + xx;
        if (lineVisible(b, i, iz, faces)) out.push(i, colour);
      }
    }
  }

  // Clip the segment to z >= NEAR; null when wholly behind.
  function clipSegment(a, b) {
    if (a[2] < NEAR && b[2] < NEAR) return null;
    const cut = (p, q) => {
      const s = (NEAR - p[2]) / (q[2] - p[2]);
      return [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), NEAR];
    };
    if (a[2] < NEAR) return [cut(a, b), b];
    if (b[2] < NEAR) return [a, cut(b, a)];
    return [a, b];
  }

  // Z-buffered drawing: every front-facing triangle fills the depth buffer
  // (in its shaded colour, or the background for the wireframe); then, for
  // the wireframe, the face edges are drawn where no surface hides them.
  function render() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    const b = buffers(w, h);
    view.drawn = 0;
    const cam = view.camera;
    if (cam) {
      let fov = Number.isFinite(cam.fov_y_deg) ? cam.fov_y_deg : 40;
      fov = Math.max(1, Math.min(170, fov));
      const f = (h / 2) / Math.tan((fov * Math.PI) / 360);
      const project = (p) => [w / 2 + (f * p[0]) / p[2], h / 2 + (f * p[1]) / p[2], 1 / p[2]];
      const wire = view.mode === "wire";
      const camPts = view.objects.map((obj) => {
        const pose = view.poses.get(obj.name) || IDENTITY;
        return obj.vertices.map((v) => applyInverse(cam.pose, apply(pose, v)));
      });
      view.objects.forEach((obj, k) => {
        const pts = camPts[k];
        for (const t of obj.triangles) {
          const tri = [pts[t[0]], pts[t[1]], pts[t[2]]];
          if (tri.some((p) => !p)) continue;
          const n = newell(tri);
          const c = mean(tri);
          const facing = -dot(n, c);
          if (!(facing > 0)) continue; // back face (the camera is at the origin)
          const poly = clipNear(tri);
          if (poly.length < 3) continue;
          const colour = wire
            ? BG_PIXEL
            : pixel(obj.colour, 0.3 + 0.7 * Math.max(0, -n[2] / (norm(n) || 1)));
          const s = poly.map(project);
          let filled = 0;
          const face = obj.faceBase + t[3];
          for (let i = 1; i + 1 < s.length; i++) {
            filled += fillTriangle(b, s[0], s[i], s[i + 1], colour, face);
          }
          if (filled > 0) view.drawn++;
        }
      });
      if (wire) {
        const out = [];
        view.objects.forEach((obj, k) => {
          const pts = camPts[k];
          const colour = pixel(obj.colour, 1);
          for (const e of obj.edges) {
            const [i, j] = e.ends;
            if (!pts[i] || !pts[j]) continue;
            const seg = clipSegment(pts[i], pts[j]);
            if (seg) drawLine(b, project(seg[0]), project(seg[1]), colour, e.faces, out);
          }
        });
        for (let i = 0; i < out.length; i += 2) b.px[out[i]] = out[i + 1];
      }
    }
    ctx.putImageData(b.image, 0, 0);
  }

  function showPanel() {
    const camId = view.camera ? String(view.camera.id) : "-";
    const time = Number.isFinite(view.time) ? view.time.toFixed(3) : "-";
    document.getElementById("time").textContent = `t = ${time} s`;
    document.getElementById("camera").textContent = `camera ${camId}`;
    document.getElementById("mode").textContent =
      view.mode === "wire" ? "shaded solid (w)" : "wireframe (w)";
    const body = document.querySelector("#states tbody");
    body.replaceChildren(
      ...view.states.map((s) => {
        const tr = document.createElement("tr");
        const m = document.createElement("td");
        m.textContent = String(s.machine);
        const st = document.createElement("td");
        st.className = "state";
        st.textContent = String(s.state);
        tr.append(m, st);
        return tr;
      })
    );
    const status =
      `updates=${view.updates} camera=${camId} mode=${view.mode} time=${time} ` +
      `objects=${view.objects.length} triangles=${view.drawn}`;
    document.getElementById("status").textContent = status;
    document.title = `viewer: ${status}`;
    document.body.dataset.updates = String(view.updates);
    document.body.dataset.camera = camId;
    document.body.dataset.mode = view.mode;
    document.body.dataset.canvas = `${canvas.clientWidth}x${canvas.clientHeight}`;
  }

  function redraw() {
    render();
    showPanel();
  }

  // At most one drawing per display frame however fast updates come; the
  // timer covers pages whose animation frames are throttled (hidden tabs,
  // headless runs).
  let redrawPending = false;
  function scheduleRedraw() {
    if (redrawPending) return;
    redrawPending = true;
    const run = () => {
      if (!redrawPending) return;
      redrawPending = false;
      redraw();
    };
    window.requestAnimationFrame(run);
    setTimeout(run, 50);
  }

  // Each edge with the (scene-wide) indices of the faces it bounds, for the
  // hidden-line test.
  function edgesWithFaces(faces, faceBase) {
    const byKey = new Map();
    faces.forEach((f, fi) => {
      for (let k = 0; k < f.length; k++) {
        const a = f[k], b = f[(k + 1) % f.length];
        if (a === b) continue;
        const key = a < b ? `${a},${b}` : `${b},${a}`;
        if (!byKey.has(key)) byKey.set(key, { ends: [Math.min(a, b), Math.max(a, b)], faces: [] });
        byKey.get(key).faces.push(faceBase + fi);
      }
    });
    return [...byKey.values()];
  }

  function onScene(msg) {
    let faceBase = 0;
    view.objects = (msg.objects || [])
      .filter((o) => o && Array.isArray(o.vertices) && Array.isArray(o.faces))
      .map((o) => {
        const faces = o.faces.filter(Array.isArray);
        const obj = {
          name: String(o.name),
          colour: finiteArray(o.colour, 3) ? o.colour : [200, 200, 200],
          vertices: o.vertices.every((v) => finiteArray(v, 3)) ? o.vertices : [],
          triangles: (o.triangles || []).filter((t) => finiteArray(t, 4)),
          edges: edgesWithFaces(faces, faceBase),
          faceBase,
        };
        faceBase += faces.length;
        return obj;
      });
  }

  function onUpdate(msg) {
    view.updates += 1;
    view.time = msg.time_s;
    if (msg.camera && validPose(msg.camera.pose)) view.camera = msg.camera;
    for (const p of msg.poses || []) {
      if (p && validPose(p.pose)) view.poses.set(String(p.name), p.pose);
    }
    if (Array.isArray(msg.states)) view.states = msg.states;
  }

  function connect() {
    const conn = document.getElementById("conn");
    const ws = new WebSocket(`ws://${window.location.host}/ws`);
    ws.onopen = () => { conn.textContent = "connected"; };
    ws.onclose = () => {
      conn.textContent = "disconnected, retrying";
      setTimeout(connect, 1000);
    };
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch (e) { return; }
      if (msg.type === "scene") onScene(msg);
      else if (msg.type === "update") onUpdate(msg);
      scheduleRedraw();
    };
  }

  function toggle() {
    view.mode = view.mode === "wire" ? "solid" : "wire";
    redraw();
  }

  document.getElementById("mode").addEventListener("click", toggle);
  window.addEventListener("keydown", (e) => { if (e.key === "w") toggle(); });
  window.addEventListener("resize", redraw);
  // Test hook: `?press=w` presses keys at load, through the real handler.
  for (const key of params.getAll("press")) {
    window.dispatchEvent(new KeyboardEvent("keydown", { key }));
  }
  redraw();
  connect();
})();
