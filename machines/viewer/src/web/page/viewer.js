// The web viewer page: draws the workcell (from the view controller's
// virtual camera or an overview), the rig's cameras as frusta, forces as
// arrows, a ghost of each tracked object's true pose, the supervisors'
// statecharts, live plots and the camera panel.
//
// Messages (see the crate's wire module): one `scene` on connect, then
// `update`s, or after the run one `replay` with every update for the time
// slider. No libraries: the page is two files in the binary. Drawing is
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
    eye: params.get("view") === "rig" ? "rig" : "overview",
    ghost: params.get("ghost") !== "off",
    drawn: 0,
    truePoses: new Map(),
    forces: [],
    errors: [],
    cameras: [],
    charts: [],
    last: new Map(), // machine -> last transition
    history: [], // [{t, values: Map}]
    images: new Map(), // camera index -> canvas
    replay: null, // {updates, index}
    overview: null,
    overlay: [],
    picked: null,
    locks: new Map(), // object -> lock state (Locked, Degraded, Lost)
  };

  const canvas = document.getElementById("view");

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

  // The frame buffers of a canvas, kept while its size stays.
  function buffers(canvas, w, h) {
    const ctx = canvas.getContext("2d");
    if (!canvas.fb) canvas.fb = { w: 0, h: 0 };
    const fb = canvas.fb;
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
        if (faces === null || lineVisible(b, i, iz, faces)) out.push(i, colour);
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

  // Z-buffered drawing of the scene's objects into `canvas` from `cam`
  // ({pose, f(h) -> focal length in pixels for a canvas h pixels high}),
  // each object at `poseOf(name)`: every front-facing triangle fills the
  // depth buffer (in its shaded colour, or the background for the
  // wireframe); then, for the wireframe, the face edges are drawn where no
  // surface hides them. Returns the buffers and the projection, for overlays.
  function renderScene(canvas, cam, poseOf, mode) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    const b = buffers(canvas, w, h);
    let drawn = 0;
    if (!cam) return { b, drawn, project: null, toCam: null };
    const f = cam.f(h);
    const project = (p) => [w / 2 + (f * p[0]) / p[2], h / 2 + (f * p[1]) / p[2], 1 / p[2]];
    const toCam = (p) => applyInverse(cam.pose, p);
    const wire = mode === "wire";
    const camPts = view.objects.map((obj) => {
      const pose = poseOf(obj.name) || IDENTITY;
      return obj.vertices.map((v) => toCam(apply(pose, v)));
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
        if (filled > 0) drawn++;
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
    return { b, drawn, project, toCam };
  }

  // World segments [[a, b], ...] drawn over the buffers in `colour`;
  // `depthTest` hides them behind surfaces. Returns how many showed.
  function drawSegments(r, segs, colour, depthTest) {
    if (!r.project) return 0;
    const out = [];
    let shown = 0;
    for (const [a, c] of segs) {
      const seg = clipSegment(r.toCam(a), r.toCam(c));
      if (!seg) continue;
      const before = out.length;
      drawLine(r.b, r.project(seg[0]), r.project(seg[1]), colour, depthTest ? [] : null, out);
      if (out.length > before) shown++;
    }
    for (let i = 0; i < out.length; i += 2) r.b.px[out[i]] = out[i + 1];
    return shown;
  }

  // The edges of object `obj` at `pose`, as world segments.
  function edgeSegments(obj, pose) {
    const pts = obj.vertices.map((v) => apply(pose, v));
    return obj.edges.map((e) => [pts[e.ends[0]], pts[e.ends[1]]]);
  }

  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const scale = (a, k) => [a[0] * k, a[1] * k, a[2] * k];
  const cross = (a, b) => [
    a[1] * b[2] - a[2] * b[1],
    a[2] * b[0] - a[0] * b[2],
    a[0] * b[1] - a[1] * b[0],
  ];
  const unit = (a) => scale(a, 1 / (norm(a) || 1));

  // A rig camera's frustum: apex and the image corners at FRUSTUM m.
  const FRUSTUM = 0.12;
  function frustumSegments(c) {
    const d = FRUSTUM;
    const hw = (c.width / 2 / c.focal_px) * d, hh = (c.height / 2 / c.focal_px) * d;
    const o = apply(c.pose, [0, 0, 0]);
    const k = [[-hw, -hh, d], [hw, -hh, d], [hw, hh, d], [-hw, hh, d]].map((p) => apply(c.pose, p));
    const segs = k.map((p) => [o, p]);
    for (let i = 0; i < 4; i++) segs.push([k[i], k[(i + 1) % 4]]);
    // A tick above the top edge shows which way is up in the image.
    const top = scale(add(k[0], k[1]), 0.5);
    segs.push([top, apply(c.pose, [0, -hh * 1.4, d])]);
    return segs;
  }

  // An arrow for a force: NEWTON_M metres per newton, with a head.
  const NEWTON_M = 0.01;
  function arrowSegments(f) {
    const tip = add(f.at, scale(f.newtons, NEWTON_M));
    const dir = sub(tip, f.at);
    const len = norm(dir);
    if (!(len > 1e-6)) return [];
    const u = unit(dir);
    const side = unit(cross(u, Math.abs(u[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0]));
    const head = Math.min(0.3 * len, 0.03);
    const back = sub(tip, scale(u, head));
    return [
      [f.at, tip],
      [tip, add(back, scale(side, head * 0.5))],
      [tip, sub(back, scale(side, head * 0.5))],
    ];
  }

  const FORCE_COLOURS = [[255, 70, 70], [230, 90, 230], [90, 220, 255]];
  const GHOST = [235, 235, 235];
  const FRUSTUM_COLOUR = [120, 200, 255];
  const OVERLAY = [60, 255, 90];

  // Camera frame looking from `eye` at `target`, world z up (x right, y down).
  function lookAt(eye, target) {
    const z = unit(sub(target, eye));
    const x = unit(cross(z, [0, 0, 1]));
    const y = cross(z, x);
    return { r: [x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]], t: eye };
  }

  // The overview: everything placed in the first update (objects, cameras),
  // seen from the front right and above.
  function overviewCamera() {
    const pts = [];
    for (const obj of view.objects) {
      const pose = view.poses.get(obj.name) || IDENTITY;
      for (const v of obj.vertices) pts.push(apply(pose, v));
    }
    for (const c of view.cameras) pts.push(c.pose.t);
    if (pts.length === 0) return null;
    const lo = [0, 1, 2].map((i) => Math.min(...pts.map((p) => p[i])));
    const hi = [0, 1, 2].map((i) => Math.max(...pts.map((p) => p[i])));
    const centre = scale(add(lo, hi), 0.5);
    const radius = Math.max(0.2, norm(sub(hi, lo)) / 2);
    const eye = add(centre, scale(unit([1.0, -1.6, 0.9]), radius * 2.6));
    return { pose: lookAt(eye, centre), f: (h) => (h / 2) / Math.tan((45 * Math.PI) / 360) };
  }

  function rigCamera() {
    const cam = view.camera;
    if (!cam) return null;
    let fov = Number.isFinite(cam.fov_y_deg) ? cam.fov_y_deg : 40;
    fov = Math.max(1, Math.min(170, fov));
    return { pose: cam.pose, f: (h) => (h / 2) / Math.tan((fov * Math.PI) / 360) };
  }

  function render() {
    if (view.eye === "overview" && !view.overview && view.updates > 0) {
      view.overview = overviewCamera();
    }
    const cam = view.eye === "overview" ? view.overview : rigCamera();
    const r = renderScene(canvas, cam, (n) => view.poses.get(n), view.mode);
    view.drawn = r.drawn;
    for (const c of view.cameras) drawSegments(r, frustumSegments(c), pixel(FRUSTUM_COLOUR, 1), true);
    if (view.ghost) {
      for (const obj of view.objects) {
        const truth = view.truePoses.get(obj.name);
        if (truth) drawSegments(r, edgeSegments(obj, truth), pixel(GHOST, 1), false);
      }
    }
    view.forces.forEach((f, i) => {
      drawSegments(r, arrowSegments(f), pixel(FORCE_COLOURS[i % FORCE_COLOURS.length], 1), false);
    });
    canvas.getContext("2d").putImageData(r.b.image, 0, 0);
    renderLocks(r);
    renderCameras();
    renderPlots();
  }

  // The tracker's lock state: a badge by each tracked object (at its
  // tracked pose, where the workcell canvas shows it) and, when an object
  // is lost, a banner over the canvas: what is drawn is only a prediction.
  const LOCK_CLASS = { Locked: "lock-locked", Degraded: "lock-degraded", Lost: "lock-lost" };
  function renderLocks(r) {
    const box = document.getElementById("badges");
    const dpr = window.devicePixelRatio || 1;
    const badges = [];
    for (const [name, state] of view.locks) {
      const obj = view.objects.find((o) => o.name === name);
      const pose = view.poses.get(name);
      let at = null;
      if (obj && pose && r.project && obj.vertices.length) {
        const c = r.toCam(apply(pose, mean(obj.vertices)));
        if (c[2] >= NEAR) at = r.project(c);
      }
      const b = document.createElement("div");
      b.className = `badge ${LOCK_CLASS[state] || "lock-unknown"}`;
      b.dataset.object = name;
      b.dataset.lock = state;
      b.textContent = `${name}: ${state}`;
      if (at && Number.isFinite(at[0]) && Number.isFinite(at[1])) {
        b.style.left = `${Math.round(at[0] / dpr) + 12}px`;
        b.style.top = `${Math.round(at[1] / dpr) - 10}px`;
      } else {
        b.classList.add("offscreen");
      }
      badges.push(b);
    }
    box.replaceChildren(...badges);
    const lost = [...view.locks].filter(([, s]) => s === "Lost").map(([n]) => n);
    const banner = document.getElementById("lost");
    banner.style.display = lost.length ? "block" : "none";
    banner.textContent = lost.length
      ? `TRACKER LOST: ${lost.join(", ")} (drawn at the tracker's prediction)`
      : "";
    document.body.dataset.locks = [...view.locks].map(([n, s]) => `${n}=${s}`).join(",");
    document.body.dataset.lost = lost.join(",");
  }

  // The camera panel: each rig camera's image (the one sent, or else the
  // scene drawn from that camera at the true poses), with the tracker's
  // model (the tracked objects' edges at their tracked poses) over it.
  function renderCameras() {
    const box = document.getElementById("cameras");
    view.overlay = view.cameras.map((c, i) => {
      let cv = box.querySelector(`canvas[data-camera="${i}"]`);
      if (!cv) {
        const fig = document.createElement("figure");
        cv = document.createElement("canvas");
        cv.dataset.camera = String(i);
        cv.style.aspectRatio = `${c.width} / ${c.height}`;
        const cap = document.createElement("figcaption");
        cap.textContent = c.name;
        fig.append(cv, cap);
        box.append(fig);
      }
      const cam = { pose: c.pose, f: (h) => c.focal_px * (h / c.height) };
      const image = view.images.get(i);
      let r;
      if (image) {
        r = renderScene(cv, null, () => null, "solid");
        const w = r.b.w, h = r.b.h;
        for (let y = 0; y < h; y++) {
          const sy = Math.min(image.height - 1, Math.floor((y * image.height) / h));
          for (let x = 0; x < w; x++) {
            const sx = Math.min(image.width - 1, Math.floor((x * image.width) / w));
            const k = sy * image.width + sx;
            r.b.px[y * w + x] = image.rgb
              ? pixel([image.rgb[3 * k], image.rgb[3 * k + 1], image.rgb[3 * k + 2]], 1)
              : pixel([image.grey[k], image.grey[k], image.grey[k]], 1);
          }
        }
        const f = cam.f(h);
        r.project = (p) => [w / 2 + (f * p[0]) / p[2], h / 2 + (f * p[1]) / p[2], 1 / p[2]];
        r.toCam = (p) => applyInverse(c.pose, p);
      } else {
        r = renderScene(cv, cam, (n) => view.truePoses.get(n) || view.poses.get(n), "solid");
      }
      // An RGB image is the tracker's own drawing of its model (its
      // estimate, control points and edges found): nothing is drawn over it.
      let shown = 0;
      if (image && image.rgb) {
        shown = image.coloured;
      } else {
        for (const obj of view.objects) {
          const tracked = view.poses.get(obj.name);
          if (view.truePoses.has(obj.name) && tracked) {
            shown += drawSegments(r, edgeSegments(obj, tracked), pixel(OVERLAY, 1), false);
          }
        }
      }
      cv.getContext("2d").putImageData(r.b.image, 0, 0);
      cv.dataset.overlay = String(shown);
      cv.dataset.source = image ? (image.rgb ? "tracker" : "camera") : "scene";
      return shown;
    });
  }

  // Live plots: each signal against time over the last PLOT_S seconds (up
  // to the replay slider in a replay), autoscaled, zero always in range.
  // Cycle times have a long, rare tail: they get a log axis (decades) and
  // their median and 99th percentile over the window in the title. Under
  // the tracking error, one band per tracked object shows its lock state.
  const PLOT_S = 10;
  const PLOT_COLOURS = ["#f87171", "#e879f9", "#facc15", "#7dd3fc", "#86efac", "#fdba74"];
  const LOCK_COLOURS = { Locked: "#22c55e", Degraded: "#eab308", Lost: "#ef4444" };
  const logAxis = (name) => name.startsWith("cycle time");
  const lockBands = (name) => name.startsWith("tracking error");
  function percentile(sorted, q) {
    if (!sorted.length) return NaN;
    return sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
  }
  function renderPlots() {
    const cv = document.getElementById("plots");
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(cv.clientWidth * dpr));
    const h = Math.max(1, Math.round(cv.clientHeight * dpr));
    if (cv.width !== w || cv.height !== h) { cv.width = w; cv.height = h; }
    const g = cv.getContext("2d");
    g.clearRect(0, 0, w, h);
    const names = [];
    for (const s of view.history) for (const n of s.values.keys()) if (!names.includes(n)) names.push(n);
    const cols = 2, rows = Math.max(1, Math.ceil(names.length / cols));
    const tEnd = view.history.length ? view.history[view.history.length - 1].t : 0;
    const tFirst = view.history.length ? view.history[0].t : 0;
    const tStart = Math.max(tFirst, tEnd - PLOT_S);
    const span = Math.max(1e-6, tEnd - tStart);
    const counts = [];
    let lostMarks = 0;
    names.forEach((name, k) => {
      const x0 = (k % cols) * (w / cols) + 40 * dpr, y0 = Math.floor(k / cols) * (h / rows) + 16 * dpr;
      const pw = w / cols - 50 * dpr, ph = h / rows - 30 * dpr;
      const log = logAxis(name);
      const recent = view.history.filter((s) => s.t >= tStart);
      const pts = recent
        .filter((s) => Number.isFinite(s.values.get(name)) && (!log || s.values.get(name) > 0))
        .map((s) => [s.t, s.values.get(name)]);
      counts.push(`${name}=${pts.length}`);
      const yOf = log ? (v) => Math.log10(v) : (v) => v;
      let lo, hi;
      if (log) {
        lo = Math.floor(Math.min(...pts.map((p) => yOf(p[1]))));
        hi = Math.ceil(Math.max(...pts.map((p) => yOf(p[1]))));
        if (!Number.isFinite(lo) || !Number.isFinite(hi)) { lo = -1; hi = 1; }
        if (hi <= lo) hi = lo + 1;
      } else {
        lo = Math.min(0, ...pts.map((p) => p[1]));
        hi = Math.max(...pts.map((p) => p[1]), lo + 1e-9);
        if (!Number.isFinite(hi)) hi = 1;
      }
      g.strokeStyle = "#4b5563";
      g.strokeRect(x0, y0, pw, ph);
      g.fillStyle = "#9fb3c8";
      g.font = `${11 * dpr}px sans-serif`;
      const last = pts.length ? pts[pts.length - 1][1] : NaN;
      let title = `${name}: ${Number.isFinite(last) ? last.toPrecision(3) : "-"}`;
      if (log) {
        const sorted = pts.map((p) => p[1]).sort((a, b) => a - b);
        const [p50, p99] = [percentile(sorted, 0.5), percentile(sorted, 0.99)];
        if (sorted.length) title += `  (p50 ${p50.toPrecision(2)}, p99 ${p99.toPrecision(2)}, log axis)`;
        for (let d = lo; d <= hi; d++) {
          const y = y0 + ph - ((d - lo) / (hi - lo)) * ph;
          g.fillText(String(10 ** d < 1 ? (10 ** d).toPrecision(1) : 10 ** d), x0 - 38 * dpr, y + 4 * dpr);
          g.strokeStyle = "#343a41";
          g.beginPath(); g.moveTo(x0, y); g.lineTo(x0 + pw, y); g.stroke();
        }
      } else {
        g.fillText(hi.toPrecision(2), x0 - 38 * dpr, y0 + 10 * dpr);
        g.fillText(lo.toPrecision(2), x0 - 38 * dpr, y0 + ph);
      }
      g.fillStyle = "#9fb3c8";
      g.fillText(title, x0, y0 - 3 * dpr);
      const xOf = (t) => x0 + ((t - tStart) / span) * pw;
      if (lockBands(name)) {
        // One band per object along the bottom, in its lock state's colour.
        const objects = [];
        for (const s of recent) for (const n of (s.locks || new Map()).keys()) if (!objects.includes(n)) objects.push(n);
        const band = 4 * dpr;
        objects.forEach((obj, j) => {
          const y = y0 + ph - (j + 1) * (band + dpr);
          recent.forEach((s, i) => {
            const state = s.locks && s.locks.get(obj);
            if (!state) return;
            if (state === "Lost") lostMarks++;
            const next = i + 1 < recent.length ? recent[i + 1].t : s.t + span / Math.max(1, recent.length);
            g.fillStyle = LOCK_COLOURS[state] || "#6b7280";
            g.fillRect(xOf(s.t), y, Math.max(dpr, xOf(next) - xOf(s.t)), band);
          });
          g.fillStyle = "#9fb3c8";
          g.fillText(obj, x0 + pw - 40 * dpr, y - dpr);
        });
      }
      g.strokeStyle = PLOT_COLOURS[k % PLOT_COLOURS.length];
      g.beginPath();
      pts.forEach(([t, v], i) => {
        const x = xOf(t), y = y0 + ph - ((yOf(v) - lo) / (hi - lo)) * ph;
        if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
      });
      g.stroke();
    });
    cv.dataset.signals = names.join(",");
    cv.dataset.points = String(view.history.length);
    cv.dataset.counts = counts.join(";");
    cv.dataset.logAxes = names.filter(logAxis).join(",");
    cv.dataset.lostMarks = String(lostMarks);
  }

  // Statecharts: nested boxes, one tree per supervisor.
  function buildCharts() {
    const box = document.getElementById("charts");
    box.replaceChildren();
    for (const chart of view.charts) {
      const div = document.createElement("div");
      div.className = "chart";
      div.dataset.machine = chart.machine;
      const title = document.createElement("div");
      title.className = "chart-title";
      title.textContent = chart.machine;
      const last = document.createElement("div");
      last.className = "chart-last";
      const nodes = chart.states.map((s, i) => {
        const n = document.createElement("div");
        n.className = "st";
        n.dataset.state = s.name;
        n.dataset.key = fold(s.name);
        const name = document.createElement("div");
        name.className = "st-name";
        name.textContent = s.name + (i === chart.initial ? " \u25cf" : "");
        n.append(name);
        n.addEventListener("click", (ev) => { ev.stopPropagation(); pick(chart, i); });
        return n;
      });
      chart.states.forEach((s, i) => {
        const parent = s.parent === null || s.parent === undefined ? null : nodes[s.parent];
        (parent || div).append(nodes[i]);
      });
      div.prepend(title, last);
      box.append(div);
    }
  }

  // Libero's folding: case-insensitive, `-` equals `_`.
  const fold = (s) => String(s).toLowerCase().replace(/-/g, "_");

  function pick(chart, i) {
    view.picked = { machine: chart.machine, state: i };
    showCharts();
  }

  function showCharts() {
    const states = new Map(view.states.map((s) => [String(s.machine), fold(s.state)]));
    const active = [];
    for (const chart of view.charts) {
      const div = document.querySelector(`.chart[data-machine="${CSS.escape(chart.machine)}"]`);
      if (!div) continue;
      const key = states.get(chart.machine);
      const leaf = chart.states.findIndex((s) => fold(s.name) === key);
      const anc = new Set();
      for (let s = leaf; s !== null && s !== undefined && s >= 0; s = chart.states[s].parent) anc.add(s);
      const t = view.last.get(chart.machine);
      div.querySelectorAll(".st").forEach((n) => {
        const i = chart.states.findIndex((s) => s.name === n.dataset.state);
        n.classList.toggle("active", i === leaf);
        n.classList.toggle("active-anc", anc.has(i) && i !== leaf);
        n.classList.toggle("to", !!t && fold(t.to) === n.dataset.key);
        n.classList.toggle("from", !!t && fold(t.from) === n.dataset.key && fold(t.from) !== fold(t.to));
        n.classList.toggle("picked", !!view.picked && view.picked.machine === chart.machine && view.picked.state === i);
      });
      div.dataset.active = leaf >= 0 ? chart.states[leaf].name : "";
      div.dataset.ancestors = [...anc].filter((i) => i !== leaf).map((i) => chart.states[i].name).join(",");
      div.dataset.last = t ? `${t.from}|${t.event}|${t.to}` : "";
      div.querySelector(".chart-last").textContent = t ? `last: ${t.from} --${t.event}--> ${t.to}` : "";
      if (leaf >= 0) active.push(`${chart.machine}=${chart.states[leaf].name}`);
    }
    document.body.dataset.active = active.join(";");
    const rows = document.getElementById("rows");
    if (view.picked) {
      const chart = view.charts.find((c) => c.machine === view.picked.machine);
      const s = chart && chart.states[view.picked.state];
      if (s) {
        const lines = s.rows.map((r) => `${r.event} -> ${r.next}${r.actions.length ? "  [" + r.actions.join(", ") + "]" : ""}`);
        rows.textContent = `${chart.machine} / ${s.name}: ${s.rows.length} rows\n` + lines.join("\n");
        rows.dataset.rows = String(s.rows.length);
      }
    }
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
    view.cameras = (msg.cameras || []).filter(
      (c) => c && validPose(c.pose) && c.focal_px > 0 && c.width > 0 && c.height > 0
    );
    view.charts = (msg.charts || []).filter((c) => c && Array.isArray(c.states));
    view.overview = null;
    document.getElementById("cameras").replaceChildren();
    buildCharts();
  }

  // Forget everything an update told (before replaying from the start).
  function resetRun() {
    view.poses = new Map();
    view.truePoses = new Map();
    view.camera = null;
    view.states = [];
    view.updates = 0;
    view.time = null;
    view.forces = [];
    view.errors = [];
    view.last = new Map();
    view.history = [];
    view.images = new Map();
    view.locks = new Map();
  }

  // A grey image, or an RGB one with the tracker's overlay (`coloured`
  // counts its pixels that are not grey: the overlay's).
  function decodeImage(m) {
    try {
      const rgb = typeof m.rgb === "string";
      const bin = atob(rgb ? m.rgb : m.grey);
      if (bin.length !== m.width * m.height * (rgb ? 3 : 1)) return null;
      const bytes = new Uint8Array(bin.length);
      for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
      if (!rgb) return { width: m.width, height: m.height, grey: bytes };
      let coloured = 0;
      for (let i = 0; i < bytes.length; i += 3) {
        const hi = Math.max(bytes[i], bytes[i + 1], bytes[i + 2]);
        const lo = Math.min(bytes[i], bytes[i + 1], bytes[i + 2]);
        if (hi - lo > 60) coloured++;
      }
      return { width: m.width, height: m.height, rgb: bytes, coloured };
    } catch (e) {
      return null;
    }
  }

  const HISTORY = 20000; // samples kept for the plots while live

  function onUpdate(msg) {
    view.updates += 1;
    view.time = msg.time_s;
    if (msg.camera && validPose(msg.camera.pose)) view.camera = msg.camera;
    for (const p of msg.poses || []) {
      if (p && validPose(p.pose)) view.poses.set(String(p.name), p.pose);
    }
    for (const p of msg.true_poses || []) {
      if (p && validPose(p.pose)) view.truePoses.set(String(p.name), p.pose);
    }
    if (Array.isArray(msg.states)) view.states = msg.states;
    if (Array.isArray(msg.errors)) view.errors = msg.errors;
    view.forces = (msg.forces || []).filter((f) => f && finiteArray(f.at, 3) && finiteArray(f.newtons, 3));
    for (const t of msg.transitions || []) {
      if (t && t.machine !== undefined) view.last.set(String(t.machine), t);
    }
    for (const im of msg.images || []) {
      const d = im && decodeImage(im);
      if (d) view.images.set(im.camera, d);
    }
    if (Array.isArray(msg.locks)) {
      view.locks = new Map(msg.locks.filter((l) => l && l.name !== undefined).map((l) => [String(l.name), String(l.state)]));
    }
    if (Number.isFinite(msg.time_s) && Array.isArray(msg.signals) && msg.signals.length) {
      const values = new Map();
      for (const s of msg.signals) if (s && Number.isFinite(s.value)) values.set(String(s.name), s.value);
      view.history.push({ t: msg.time_s, values, locks: new Map(view.locks) });
      if (view.history.length > HISTORY) view.history.splice(0, view.history.length - HISTORY);
    }
  }

  // The replay: every update of the run, and the slider over them.
  function onReplay(msg) {
    const updates = (msg.updates || []).filter((u) => u && u.type === "update");
    view.replay = { updates, index: updates.length - 1 };
    const slider = document.getElementById("slider");
    slider.max = String(Math.max(0, updates.length - 1));
    slider.value = slider.max;
    document.getElementById("replay").style.display = updates.length ? "flex" : "none";
    seek(updates.length - 1);
    const at = params.get("seek");
    if (at !== null && updates.length) {
      // Test hook: move the slider as a user would, through its handler.
      slider.value = String(Math.max(0, Math.min(updates.length - 1, Number(at) || 0)));
      slider.dispatchEvent(new Event("input"));
    }
  }

  function seek(index) {
    if (!view.replay) return;
    resetRun();
    const n = Math.min(index, view.replay.updates.length - 1);
    for (let i = 0; i <= n; i++) onUpdate(view.replay.updates[i]);
    view.replay.index = n;
    const time = Number.isFinite(view.time) ? view.time.toFixed(2) : "-";
    document.getElementById("replay-time").textContent = `${time} s (${n + 1}/${view.replay.updates.length})`;
    scheduleRedraw();
  }

  function showPanel() {
    const camId = view.camera ? String(view.camera.id) : "-";
    const time = Number.isFinite(view.time) ? view.time.toFixed(3) : "-";
    document.getElementById("time").textContent = `t = ${time} s`;
    document.getElementById("camera").textContent =
      `camera ${camId}` + (view.eye === "overview" ? " (showing the overview)" : "");
    document.getElementById("mode").textContent =
      view.mode === "wire" ? "shaded solid (w)" : "wireframe (w)";
    document.getElementById("eye").textContent =
      view.eye === "overview" ? "view controller's camera (o)" : "overview (o)";
    document.getElementById("ghost").textContent = `ghost of true pose: ${view.ghost ? "on" : "off"} (g)`;
    document.getElementById("errors").textContent = view.errors
      .filter((e) => e && Number.isFinite(e.mm))
      .map((e) => `tracking error ${e.name}: ${e.mm.toFixed(2)} mm, ${Number(e.deg).toFixed(2)} deg`)
      .join("; ");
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
    showCharts();
    const replay = view.replay ? ` replay=${view.replay.index}/${view.replay.updates.length}` : "";
    const status =
      `updates=${view.updates} camera=${camId} mode=${view.mode} eye=${view.eye} time=${time} ` +
      `objects=${view.objects.length} triangles=${view.drawn} overlay=${view.overlay.join(",")}${replay}`;
    document.getElementById("status").textContent = status;
    document.title = `viewer: ${status}`;
    const d = document.body.dataset;
    d.updates = String(view.updates);
    d.camera = camId;
    d.mode = view.mode;
    d.eye = view.eye;
    d.time = time;
    d.overlay = view.overlay.join(",");
    d.images = String(view.images.size);
    d.replay = view.replay ? String(view.replay.index) : "";
    d.canvas = `${canvas.clientWidth}x${canvas.clientHeight}`;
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

  function connect() {
    const conn = document.getElementById("conn");
    const ws = new WebSocket(`ws://${window.location.host}/ws`);
    ws.onopen = () => { conn.textContent = "connected"; };
    ws.onclose = () => {
      // After a replay the run is over: the page keeps it.
      if (view.replay) { conn.textContent = "replay (the viewer has stopped)"; return; }
      conn.textContent = "disconnected, retrying";
      setTimeout(connect, 1000);
    };
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch (e) { return; }
      if (msg.type === "scene") { onScene(msg); resetRun(); }
      else if (msg.type === "update") onUpdate(msg);
      else if (msg.type === "replay") { onReplay(msg); conn.textContent = "replay of the run"; }
      scheduleRedraw();
    };
  }

  const toggles = {
    w: () => { view.mode = view.mode === "wire" ? "solid" : "wire"; },
    o: () => { view.eye = view.eye === "overview" ? "rig" : "overview"; },
    g: () => { view.ghost = !view.ghost; },
  };
  function press(key) {
    if (!toggles[key]) return;
    toggles[key]();
    redraw();
  }

  document.getElementById("mode").addEventListener("click", () => press("w"));
  document.getElementById("eye").addEventListener("click", () => press("o"));
  document.getElementById("ghost").addEventListener("click", () => press("g"));
  document.getElementById("slider").addEventListener("input", (e) => seek(Number(e.target.value)));
  window.addEventListener("keydown", (e) => press(e.key));
  window.addEventListener("resize", redraw);
  // Test hooks: `?press=w` presses keys at load, through the real handler;
  // `?click=MACHINE/STATE` clicks a statechart box once the scene is in.
  for (const key of params.getAll("press")) {
    window.dispatchEvent(new KeyboardEvent("keydown", { key }));
  }
  const click = params.get("click");
  if (click) {
    const [machine, state] = click.split("/");
    const tryClick = () => {
      const div = document.querySelector(`.chart[data-machine="${CSS.escape(machine)}"]`);
      const n = div && div.querySelector(`.st[data-key="${CSS.escape(fold(state))}"]`);
      if (n) n.click(); else setTimeout(tryClick, 20);
    };
    tryClick();
  }
  redraw();
  connect();
})();
