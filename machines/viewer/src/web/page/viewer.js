// The web viewer page: draws the workcell from the virtual camera.
//
// Messages (see the crate's wire module): one `scene` on connect, then
// `update`s with the camera, object poses and supervisor states. Drawing is a
// painter's algorithm over back-face-culled, near-clipped polygons, far to
// near: "solid" fills each face with its object colour shaded by a headlight;
// "wire" fills faces with the background and strokes their edges, which hides
// the lines behind nearer faces (hidden-line wireframe).
"use strict";
(function () {
  const BG = "rgb(30,34,38)";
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

  function rgb(c, k) {
    const f = (x) => Math.max(0, Math.min(255, Math.round(x * k)));
    return `rgb(${f(c[0])},${f(c[1])},${f(c[2])})`;
  }

  function render() {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(h * dpr);
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = BG;
    ctx.fillRect(0, 0, w, h);
    view.drawn = 0;
    const cam = view.camera;
    if (!cam) return;
    let fov = Number.isFinite(cam.fov_y_deg) ? cam.fov_y_deg : 40;
    fov = Math.max(1, Math.min(170, fov));
    const f = (h / 2) / Math.tan((fov * Math.PI) / 360);
    const polys = [];
    for (const obj of view.objects) {
      const pose = view.poses.get(obj.name) || IDENTITY;
      const pts = obj.vertices.map((v) => applyInverse(cam.pose, apply(pose, v)));
      for (const face of obj.faces) {
        const poly = face.map((i) => pts[i]);
        if (poly.length < 3 || poly.some((p) => !p)) continue;
        const n = newell(poly);
        const c = mean(poly);
        const facing = -dot(n, c);
        if (!(facing > 0)) continue; // back face (the camera is at the origin)
        const clipped = clipNear(poly);
        if (clipped.length < 3) continue;
        polys.push({
          depth: mean(clipped)[2],
          shade: facing / (norm(n) * norm(c) || 1),
          colour: obj.colour,
          pts: clipped.map((p) => [w / 2 + (f * p[0]) / p[2], h / 2 + (f * p[1]) / p[2]]),
        });
      }
    }
    polys.sort((a, b) => b.depth - a.depth);
    ctx.lineJoin = "round";
    for (const p of polys) {
      ctx.beginPath();
      ctx.moveTo(p.pts[0][0], p.pts[0][1]);
      for (let i = 1; i < p.pts.length; i++) ctx.lineTo(p.pts[i][0], p.pts[i][1]);
      ctx.closePath();
      if (view.mode === "wire") {
        ctx.fillStyle = BG;
        ctx.fill();
        ctx.strokeStyle = rgb(p.colour, 1);
        ctx.lineWidth = 1.5;
        ctx.stroke();
      } else {
        const fill = rgb(p.colour, 0.3 + 0.7 * p.shade);
        ctx.fillStyle = fill;
        ctx.fill();
        ctx.strokeStyle = fill; // closes the seams between faces
        ctx.lineWidth = 1;
        ctx.stroke();
      }
    }
    view.drawn = polys.length;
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
      `objects=${view.objects.length} faces=${view.drawn}`;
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

  function onScene(msg) {
    view.objects = (msg.objects || []).filter(
      (o) => o && Array.isArray(o.vertices) && Array.isArray(o.faces)
    ).map((o) => ({
      name: String(o.name),
      colour: finiteArray(o.colour, 3) ? o.colour : [200, 200, 200],
      vertices: o.vertices.filter((v) => finiteArray(v, 3)).length === o.vertices.length
        ? o.vertices : [],
      faces: o.faces.filter(Array.isArray),
    }));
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
      redraw();
    };
  }

  function toggle() {
    view.mode = view.mode === "wire" ? "solid" : "wire";
    redraw();
  }

  document.getElementById("mode").addEventListener("click", toggle);
  window.addEventListener("keydown", (e) => { if (e.key === "w") toggle(); });
  window.addEventListener("resize", redraw);
  redraw();
  connect();
})();
