/* The replay of `crawl run --animate FILE.html`: the frames (JSON in #kc-data, world frame
 * in mm: x along the pipe, y up) drawn with three.js (inlined above as the global THREE).
 * URL hash "#t=T": seek to time T (s) and pause. window.kcReady becomes true once the frame
 * asked for is rendered (for the headless tests). */
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('kc-data').textContent);
  const F = D.frames, S = D.segments, NS = D.sheet_points, U = D.point_unit; /* mm per unit of p */
  const PHASE = ['I stretch', 'II stretch jump', 'III compress', 'IV compress jump'];
  const STATE_COLOR = [0x9a9a9a, 0x1f9e3a, 0xe0321e];
  document.getElementById('title').textContent = D.title;

  /* point layout of a frame (sim/io/replay.h): per segment 2N polygon vertices, then per tip
   * NS sheet points, 8 foam corners, the contact point */
  const segBase = [];
  let np = 0;
  for (const s of S) { segBase.push(np); np += 2 * s.N; }
  const tipBase = [];
  for (let t = 0; t < D.tips.length; t++) { tipBase.push(np); np += NS + 9; }
  const V = (i, top, j) => segBase[i] + (top ? S[i].N : 0) + ((j % S[i].N) + S[i].N) % S[i].N;

  const el = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setClearColor(0xffffff);
  el.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(35, 1, 1, 10000);
  scene.add(new THREE.AmbientLight(0xffffff, 1.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(0.4, 1, 0.8);
  scene.add(sun);

  /* the geometry: one position buffer per frame, shared by every part */
  const pos = new THREE.BufferAttribute(new Float32Array(3 * np), 3);
  pos.setUsage(THREE.DynamicDrawUsage);
  function part(index, make) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', pos);
    g.setIndex(index);
    const o = make(g);
    o.frustumCulled = false;
    scene.add(o);
    return o;
  }
  const facets = [], plates = [], mountain = [], valley = [], edges = [];
  S.forEach((s, i) => {
    for (let j = 0; j < s.N; j++) {
      facets.push(V(i, 0, j), V(i, 1, j), V(i, 1, j + 1), V(i, 0, j), V(i, 0, j + 1), V(i, 1, j + 1));
      mountain.push(V(i, 0, j), V(i, 1, j));
      valley.push(V(i, 0, j), V(i, 1, j + 1));
      edges.push(V(i, 0, j), V(i, 0, j + 1), V(i, 1, j), V(i, 1, j + 1));
    }
    const plate = (top) => { for (let j = 1; j + 1 < s.N; j++) plates.push(V(i, top, 0), V(i, top, j), V(i, top, j + 1)); };
    plate(0);
    if (i === S.length - 1) plate(1);
  });
  const facetMesh = part(facets, (g) => { g.computeVertexNormals(); return new THREE.Mesh(g,
    new THREE.MeshLambertMaterial({ color: 0xf2d79b, side: THREE.DoubleSide, transparent: true, opacity: 0.85 })); });
  part(plates, (g) => new THREE.Mesh(g, new THREE.MeshLambertMaterial({ color: 0x7f8c99, side: THREE.DoubleSide })));
  part(mountain, (g) => new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0xc0392b })));
  part(valley, (g) => new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0x2e5fc9 })));
  part(edges, (g) => new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0x222222 })));
  /* the anchors: the sheet as a line, each foam a box coloured by its segment's tip state */
  const sheets = [], foams = [];
  D.tips.forEach((seg, t) => {
    const b = tipBase[t];
    for (let q = 0; q + 1 < NS; q++) sheets.push(b + q, b + q + 1);
    const c = (k) => b + NS + k;
    const box = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
    const tri = [];
    for (const f of box) tri.push(c(f[0]), c(f[1]), c(f[2]), c(f[0]), c(f[2]), c(f[3]));
    foams.push(part(tri, (g) => new THREE.Mesh(g, new THREE.MeshLambertMaterial({ color: 0x9a9a9a, side: THREE.DoubleSide }))));
  });
  part(sheets, (g) => new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0x333333 })));
  /* the sheets as strips as wide as the foam (along the hinge: foam corner 4 - corner 0) */
  const ribbon = new THREE.BufferAttribute(new Float32Array(D.tips.length * NS * 6), 3);
  ribbon.setUsage(THREE.DynamicDrawUsage);
  const ribbonIdx = [];
  D.tips.forEach((seg, t) => {
    for (let q = 0; q + 1 < NS; q++) {
      const a = 2 * (t * NS + q);
      ribbonIdx.push(a, a + 1, a + 3, a, a + 3, a + 2);
    }
  });
  const ribbonGeo = new THREE.BufferGeometry();
  ribbonGeo.setAttribute('position', ribbon);
  ribbonGeo.setIndex(ribbonIdx);
  const ribbonMesh = new THREE.Mesh(ribbonGeo, new THREE.MeshLambertMaterial({ color: 0xd8d2c0, side: THREE.DoubleSide }));
  ribbonMesh.frustumCulled = false;
  scene.add(ribbonMesh);
  function updateRibbons() {
    const P = pos.array, R = ribbon.array;
    D.tips.forEach((seg, t) => {
      const b = tipBase[t], c0 = 3 * (b + NS), c4 = 3 * (b + NS + 4);
      for (let q = 0; q < NS; q++) {
        const o = 3 * (b + q), r = 6 * (t * NS + q);
        for (let c = 0; c < 3; c++) {
          const h = 0.5 * (P[c4 + c] - P[c0 + c]);
          R[r + c] = P[o + c] - h;
          R[r + 3 + c] = P[o + c] + h;
        }
      }
    });
    ribbon.needsUpdate = true;
    ribbonGeo.computeVertexNormals();
  }
  const tipDots = D.tips.map(() => {
    const m = new THREE.Mesh(new THREE.SphereGeometry(2, 12, 8), new THREE.MeshLambertMaterial({ color: 0x9a9a9a }));
    scene.add(m);
    return m;
  });

  /* the pipe, cut away: its far half (z < 0) over the whole run, rings every 20 mm */
  let xmin = Infinity, xmax = -Infinity;
  for (const f of F) { xmin = Math.min(xmin, f.tail); xmax = Math.max(xmax, f.head); }
  const Rp = D.pipe_radius > 0 ? D.pipe_radius : 0;
  const pad = 30, L = xmax - xmin + 2 * pad, xc = 0.5 * (xmin + xmax);
  if (Rp > 0) {
    const surf = [], idx = [], K = 48, x0 = xc - L / 2, x1 = xc + L / 2;
    for (let k = 0; k <= K; k++) {
      const a = Math.PI + Math.PI * k / K;
      surf.push(x0, Rp * Math.cos(a), Rp * Math.sin(a), x1, Rp * Math.cos(a), Rp * Math.sin(a));
      if (k < K) idx.push(2 * k, 2 * k + 1, 2 * k + 3, 2 * k, 2 * k + 3, 2 * k + 2);
    }
    const pg = new THREE.BufferGeometry();
    pg.setAttribute('position', new THREE.Float32BufferAttribute(surf, 3));
    pg.setIndex(idx);
    pg.computeVertexNormals();
    scene.add(new THREE.Mesh(pg, new THREE.MeshLambertMaterial({ color: 0xb8c4cc, side: THREE.DoubleSide, transparent: true, opacity: 0.35, depthWrite: false })));
    const ring = [];
    for (let x = Math.floor((xc - L / 2) / 20) * 20; x <= xc + L / 2; x += 20)
      for (let k = 0; k < 32; k++) {
        const a0 = Math.PI + Math.PI * k / 32, a1 = Math.PI + Math.PI * (k + 1) / 32;
        ring.push(x, Rp * Math.cos(a0), Rp * Math.sin(a0), x, Rp * Math.cos(a1), Rp * Math.sin(a1));
      }
    const rg = new THREE.BufferGeometry();
    rg.setAttribute('position', new THREE.Float32BufferAttribute(ring, 3));
    scene.add(new THREE.LineSegments(rg, new THREE.LineBasicMaterial({ color: 0x8899a6 })));
  }

  /* the camera: from the open side (+z), a little above, orbiting the robot's middle */
  const view = { yaw: 0.5, pitch: 0.35, dist: Math.max(340, 7 * (Rp || 50)) };
  let target = new THREE.Vector3();
  function placeCamera() {
    const c = Math.cos(view.pitch);
    camera.position.set(target.x + view.dist * c * Math.sin(view.yaw), target.y + view.dist * Math.sin(view.pitch),
                        target.z + view.dist * c * Math.cos(view.yaw));
    camera.lookAt(target);
  }
  let drag = null;
  renderer.domElement.addEventListener('pointerdown', (e) => { drag = [e.clientX, e.clientY]; });
  window.addEventListener('pointerup', () => { drag = null; });
  window.addEventListener('pointermove', (e) => {
    if (!drag) return;
    view.yaw -= 0.01 * (e.clientX - drag[0]);
    view.pitch = Math.max(-1.4, Math.min(1.4, view.pitch + 0.01 * (e.clientY - drag[1])));
    drag = [e.clientX, e.clientY];
    dirty = true;
  });
  renderer.domElement.addEventListener('wheel', (e) => { view.dist *= Math.exp(0.001 * e.deltaY); e.preventDefault(); dirty = true; }, { passive: false });

  /* the head and tail trace */
  const tc = document.getElementById('trace'), tx = tc.getContext('2d');
  const t0 = F.length ? F[0].t : 0, t1 = F.length ? F[F.length - 1].t : 1;
  let ymin = Infinity, ymax = -Infinity;
  for (const f of F) { ymin = Math.min(ymin, f.tail); ymax = Math.max(ymax, f.head); }
  if (!(ymax > ymin)) { ymin -= 1; ymax += 1; }
  function drawTrace(k) {
    const W = tc.width, H = tc.height, m = 50;
    const X = (t) => m + (W - 1.5 * m) * (t - t0) / Math.max(t1 - t0, 1e-9);
    const Y = (y) => H - m - (H - 1.5 * m) * (y - ymin) / (ymax - ymin);
    tx.fillStyle = '#fff'; tx.fillRect(0, 0, W, H);
    tx.strokeStyle = '#999'; tx.lineWidth = 1; tx.strokeRect(m, 0.5 * m, W - 1.5 * m, H - 1.5 * m);
    tx.fillStyle = '#333'; tx.font = '20px sans-serif';
    tx.fillText(t0.toFixed(1) + ' s', m, H - m + 24); tx.fillText(t1.toFixed(1) + ' s', W - 2 * m, H - m + 24);
    tx.fillText(ymax.toFixed(0), 2, 0.5 * m + 16); tx.fillText(ymin.toFixed(0), 2, H - m);
    for (const [key, col] of [['head', '#d22'], ['tail', '#23c']]) {
      tx.strokeStyle = col; tx.lineWidth = 2; tx.beginPath();
      F.forEach((f, i) => { const x = X(f.t), y = Y(f[key]); if (i) tx.lineTo(x, y); else tx.moveTo(x, y); });
      tx.stroke();
    }
    tx.strokeStyle = '#000'; tx.beginPath(); tx.moveTo(X(F[k].t), 0.5 * m); tx.lineTo(X(F[k].t), H - m); tx.stroke();
  }

  /* frames */
  const slider = document.getElementById('slider'), status = document.getElementById('status');
  const playBtn = document.getElementById('play'), speedSel = document.getElementById('speed');
  slider.max = String(Math.max(F.length - 1, 0));
  function findFrame(t) { /* the last frame at or before t */
    let lo = 0, hi = F.length - 1;
    if (t <= F[0].t) return 0;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (F[mid].t <= t) lo = mid; else hi = mid - 1; }
    return lo;
  }
  let cur = -1, dirty = true;
  const follow = !/[#&]follow=0/.test(location.hash); /* follow=0: the camera on the run's middle */
  function show(k) {
    const f = F[k];
    for (let q = 0; q < f.p.length; q++) pos.array[q] = U * f.p[q];
    pos.needsUpdate = true;
    facetMesh.geometry.computeVertexNormals();
    updateRibbons();
    D.tips.forEach((seg, t) => {
      const c = STATE_COLOR[f.state[seg]];
      foams[t].material.color.setHex(c);
      tipDots[t].material.color.setHex(c);
      const b = 3 * (tipBase[t] + NS + 8);
      tipDots[t].position.set(U * f.p[b], U * f.p[b + 1], U * f.p[b + 2]);
    });
    target.set(follow ? 0.5 * (f.head + f.tail) : xc, 0, 0);
    status.textContent = 't = ' + f.t.toFixed(3) + ' s  cycle ' + (f.cycle + 1) + '  phase ' + PHASE[f.phase];
    document.getElementById('info').textContent = 'head ' + f.head.toFixed(1) + ' mm, tail ' + f.tail.toFixed(1) +
      ' mm; frame ' + (k + 1) + ' of ' + F.length + ' (' + D.fps + ' per simulated second, every jump step kept)';
    slider.value = String(k);
    drawTrace(k);
    cur = k;
    dirty = true;
  }
  function resize() {
    const w = Math.max(el.clientWidth, 1), h = Math.max(el.clientHeight, 1);
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    dirty = true;
  }
  window.addEventListener('resize', resize);

  let playing = true, simT = F.length ? F[0].t : 0, last = null;
  const m = /[#&]t=([-+0-9.eE]+)/.exec(location.hash);
  if (m) { playing = false; simT = parseFloat(m[1]); }
  /* screen box (pixels of the view, y down) of the robot's points at the frame shown */
  window.kcRobotBox = function () {
    const f = F[cur], v = new THREE.Vector3(), w = el.clientWidth, h = el.clientHeight;
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (let q = 0; q < np; q++) {
      v.set(U * f.p[3 * q], U * f.p[3 * q + 1], U * f.p[3 * q + 2]).project(camera);
      const x = (v.x + 1) / 2 * w, y = (1 - v.y) / 2 * h;
      x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
    }
    return [x0, y0, x1, y1];
  };
  playBtn.textContent = playing ? 'pause' : 'play';
  playBtn.addEventListener('click', () => { playing = !playing; playBtn.textContent = playing ? 'pause' : 'play'; last = null; if (cur === F.length - 1) simT = F[0].t; });
  slider.addEventListener('input', () => { playing = false; playBtn.textContent = 'play'; simT = F[+slider.value].t; show(+slider.value); });
  window.kcReady = false;
  function tick(now) {
    if (playing && F.length) {
      if (last !== null) simT += parseFloat(speedSel.value) * (now - last) / 1000;
      last = now;
      if (simT >= t1) { simT = t1; playing = false; playBtn.textContent = 'play'; }
    }
    const k = F.length ? findFrame(simT) : -1;
    if (k !== cur && k >= 0) show(k);
    if (dirty) { placeCamera(); renderer.render(scene, camera); dirty = false; }
    if (!playing && cur >= 0) window.kcReady = true;
    requestAnimationFrame(tick);
  }
  resize();
  requestAnimationFrame(tick);
})();
