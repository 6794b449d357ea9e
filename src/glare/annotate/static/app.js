// GLARE annotator front end: three.js view, relation list, editing, review mode, failure loop.
// Every edit goes to the server, which journals it before answering, so closing the tab loses nothing.
import * as THREE from './vendor/three.module.js';
import { OrbitControls } from './vendor/OrbitControls.js';

const COLORS = { congruent: 0x2f6fdf, concentric: 0x10a5a0, screwed: 0x2e9d3a };
const UNCERTAIN = 0xf08c00;
const PICKED = 0xffd21f;
const PALETTE = [0xb9c3cf, 0xd8c8b0, 0xc3d3c0, 0xcfc0d6, 0xbfd3df, 0xe0d0c8, 0xc8c8b8, 0xd0d8e8];
const $ = (id) => document.getElementById(id);

const app = {
  state: null,          // last /api/state
  scene: null,          // /api/scene index
  parts: new Map(),     // name -> {mesh, faceIds, base, offset, hidden, transparent, info}
  selectedRel: null,
  selectedPart: null,
  pick: null,           // null | {stage: 'a'|'b', a: {part, face}}
  review: null,         // null | {queue: [ids], pos}
  busy: false,
};
// Timings are milliseconds since navigation start (performance.now()), for bench/annotate_load.py.
window.glare = { ready: false, timing: { script_ms: performance.now() }, app };

// ------------------------------------------------------------------ server calls
async function api(route, body) {
  // The token ties this page to the server session (and file) it was loaded from.
  const headers = { 'Content-Type': 'application/json', 'X-Glare-Token': app.state ? app.state.token : '' };
  const opts = body === undefined ? {} : { method: 'POST', headers, body: JSON.stringify(body) };
  const res = await fetch(route, opts);
  const data = await res.json().catch(() => ({ error: `bad reply (${res.status})` }));
  if (!res.ok) {
    const err = new Error(data.error || `HTTP ${res.status}`);
    err.status = res.status;
    throw err;
  }
  return data;
}

function showError(err) {
  if (err.status === 409) {
    const banner = $('banner');
    banner.hidden = false;
    banner.innerHTML = '';
    banner.append(text('b', 'Not applied: '), document.createTextNode(err.message + ' '));
    const reload = button('Reload', () => location.reload());
    banner.append(reload);
  }
  message(err.message, true);
}

function message(msg, isError = false) {
  const box = document.createElement('div');
  box.textContent = msg;
  if (isError) box.className = 'error';
  $('messages').prepend(box);
  while ($('messages').children.length > 4) $('messages').lastChild.remove();
}

async function edit(op) {
  if (app.busy) return;
  app.busy = true;
  try {
    setState(await api('/api/edit', { ...op, base_version: app.state.version }));
  } catch (err) { showError(err); } finally { app.busy = false; }
}

// ------------------------------------------------------------------ three.js scene
const canvas = $('canvas');
let renderer = null;
try {
  renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setClearColor(0xe9edf2);
  renderer.setPixelRatio(window.devicePixelRatio || 1);
} catch (err) {
  message('WebGL is not available in this browser: the 3D view is off, the lists still work. ' + err.message, true);
}
const scene3 = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(40, 1, 0.1, 1e6);
camera.up.set(0, 0, 1); // CAD convention: z up (OrbitControls reads `up` once, at construction)
const controls = new OrbitControls(camera, canvas);
controls.addEventListener('change', render);
scene3.add(new THREE.HemisphereLight(0xffffff, 0x667080, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
scene3.add(sun);
const partGroup = new THREE.Group();
const relGroup = new THREE.Group();
scene3.add(partGroup, relGroup);
let sceneCenter = new THREE.Vector3();
let sceneSize = 1;

function resize() {
  const { clientWidth: w, clientHeight: h } = canvas;
  if (renderer) renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  render();
}
window.addEventListener('resize', resize);

let frameQueued = false;
function render() {
  if (!renderer || frameQueued) return;
  frameQueued = true;
  requestAnimationFrame(() => {
    frameQueued = false;
    sun.position.copy(camera.position);
    renderer.render(scene3, camera);
  });
}

function buildParts(index, buffer) {
  index.parts.forEach((p, i) => {
    const verts = new Float32Array(buffer, p.vertices[0], p.vertices[1]);
    const tris = new Uint32Array(buffer, p.triangles[0], p.triangles[1]);
    const faceIds = new Int32Array(buffer, p.face_ids[0], p.face_ids[1]);
    const m = faceIds.length;
    // Unshared vertices: each triangle is coloured by its own face, and picks map to faces.
    const pos = new Float32Array(m * 9);
    for (let t = 0; t < m; t++) {
      for (let k = 0; k < 3; k++) {
        const v = tris[3 * t + k] * 3;
        pos[9 * t + 3 * k] = verts[v]; pos[9 * t + 3 * k + 1] = verts[v + 1]; pos[9 * t + 3 * k + 2] = verts[v + 2];
      }
    }
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    geom.setAttribute('color', new THREE.BufferAttribute(new Float32Array(m * 9), 3));
    geom.computeVertexNormals();
    geom.computeBoundingSphere();
    const mat = new THREE.MeshStandardMaterial({ vertexColors: true, side: THREE.DoubleSide, roughness: 0.75, metalness: 0.05,
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 });
    const mesh = new THREE.Mesh(geom, mat);
    mesh.userData.part = p.name;
    partGroup.add(mesh);
    app.parts.set(p.name, { mesh, faceIds, base: new THREE.Color(PALETTE[i % PALETTE.length]), offset: new THREE.Vector3(),
      hidden: false, transparent: false, info: p, faces: new Map(p.faces.map((f) => [f.index, f])) });
  });
  const [lo, hi] = index.bounds;
  const a = new THREE.Vector3(...lo), b = new THREE.Vector3(...hi);
  sceneCenter = a.clone().add(b).multiplyScalar(0.5);
  sceneSize = Math.max(a.distanceTo(b), 1e-6);
  camera.near = sceneSize / 1000; camera.far = sceneSize * 100;
  frame(sceneCenter, sceneSize, new THREE.Vector3(1, -1.4, 0.9));
}

function frame(center, size, from) {
  controls.target.copy(center);
  camera.position.copy(center).add(from.clone().normalize().multiplyScalar(size * 1.6));
  camera.updateProjectionMatrix();
  controls.update();
  render();
}

function facesOfSelected(partName) {
  // face id -> colour for the selected relation's faces on this part
  const out = new Map();
  const rel = app.state && app.state.relations.find((r) => r.id === app.selectedRel);
  if (rel) {
    const side = rel.parts.indexOf(partName);
    if (side >= 0) for (const f of rel.faces[side]) out.set(f, new THREE.Color(COLORS[rel.type]));
  }
  if (app.pick && app.pick.a && app.pick.a.part === partName) out.set(app.pick.a.face, new THREE.Color(PICKED));
  if (app.pick && app.pick.b && app.pick.b.part === partName) out.set(app.pick.b.face, new THREE.Color(PICKED));
  return out;
}

function paintPart(name) {
  const p = app.parts.get(name);
  const failure = app.state && app.state.failure;
  let base = p.base.clone();
  if (failure && failure.unremoved.some((u) => u.part === name)) base = new THREE.Color(0xe07070);
  else if (failure && failure.unremoved.some((u) => u.blockers.includes(name))) base = new THREE.Color(0xf0b060);
  if (app.selectedPart === name) base.lerp(new THREE.Color(0xffffff), 0.35);
  const special = facesOfSelected(name);
  const colors = p.mesh.geometry.attributes.color;
  const arr = colors.array;
  for (let t = 0; t < p.faceIds.length; t++) {
    const c = special.get(p.faceIds[t]) || base;
    for (let k = 0; k < 3; k++) { arr[9 * t + 3 * k] = c.r; arr[9 * t + 3 * k + 1] = c.g; arr[9 * t + 3 * k + 2] = c.b; }
  }
  colors.needsUpdate = true;
  const opacity = Number($('opacity').value) / 100;
  const alpha = p.transparent ? Math.min(opacity, 0.25) : opacity;
  p.mesh.material.transparent = alpha < 1;
  p.mesh.material.opacity = alpha;
  p.mesh.material.depthWrite = alpha >= 1;
  p.mesh.visible = !p.hidden;
}

function paintAll() { for (const name of app.parts.keys()) paintPart(name); render(); }

function applyExplode() {
  const k = Number($('explode').value) / 100 * 1.5;
  for (const p of app.parts.values()) {
    const c = new THREE.Vector3(...p.info.centroid);
    p.offset.copy(c.sub(sceneCenter).multiplyScalar(k));
    p.mesh.position.copy(p.offset);
  }
  drawRelations();
}

function lineMaterial(color, dashed) {
  const opts = { color, depthTest: false, transparent: true, opacity: 0.95 };
  return dashed ? new THREE.LineDashedMaterial({ ...opts, dashSize: sceneSize / 120, gapSize: sceneSize / 200 })
    : new THREE.LineBasicMaterial(opts);
}

function drawRelations() {
  for (const child of [...relGroup.children]) { relGroup.remove(child); child.geometry && child.geometry.dispose(); }
  if (!app.state) return;
  const arrow = sceneSize / 14;
  for (const r of app.state.relations) {
    if (r.status === 'rejected') continue;
    const pa = app.parts.get(r.parts[0]), pb = app.parts.get(r.parts[1]);
    if (!pa || !pb || pa.hidden || pb.hidden) continue;
    const shift = pa.offset.clone().add(pb.offset).multiplyScalar(0.5);
    const color = r.id === app.selectedRel ? 0xff2d95 : COLORS[r.type];
    const uncertain = r.uncertain && r.status === 'pending';
    const o = new THREE.Vector3(...r.origin).add(shift);
    const d = new THREE.Vector3(...r.direction);
    const pts = [];
    if (r.type === 'congruent' && r.region && r.region.polygon) {
      for (const q of r.region.polygon) pts.push(new THREE.Vector3(...q).add(shift));
      pts.push(pts[0].clone());
    }
    const group = [];
    if (pts.length) group.push(new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), lineMaterial(color, uncertain)));
    if (r.type !== 'congruent') {
      const [lo, hi] = r.region && r.region.interval ? r.region.interval : [-arrow / 2, arrow / 2];
      const seg = [o.clone().addScaledVector(d, lo), o.clone().addScaledVector(d, hi)];
      group.push(new THREE.Line(new THREE.BufferGeometry().setFromPoints(seg), lineMaterial(color, uncertain)));
      const radius = r.region && r.region.radius > 0 ? r.region.radius : arrow / 6;
      const u = new THREE.Vector3(1, 0, 0);
      if (Math.abs(u.dot(d)) > 0.9) u.set(0, 1, 0);
      u.cross(d).normalize();
      const v = d.clone().cross(u);
      const ring = [];
      for (let i = 0; i <= 40; i++) {
        const a = (i / 40) * Math.PI * 2;
        ring.push(o.clone().addScaledVector(u, Math.cos(a) * radius).addScaledVector(v, Math.sin(a) * radius));
      }
      group.push(new THREE.Line(new THREE.BufferGeometry().setFromPoints(ring), lineMaterial(color, uncertain)));
    }
    // The direction: the contact normal from b into a, or the axis a leaves along.
    const tip = o.clone().addScaledVector(d, arrow);
    group.push(new THREE.Line(new THREE.BufferGeometry().setFromPoints([o, tip]), lineMaterial(color, false)));
    if (uncertain) {
      const marker = new THREE.Mesh(new THREE.SphereGeometry(sceneSize / 150, 10, 8),
        new THREE.MeshBasicMaterial({ color: UNCERTAIN, depthTest: false }));
      marker.position.copy(o);
      group.push(marker);
    }
    for (const obj of group) {
      if (obj.isLine) obj.computeLineDistances();
      obj.renderOrder = 10;
      obj.userData.rel = r.id;
      relGroup.add(obj);
    }
  }
  render();
}

// ------------------------------------------------------------------ picking
const raycaster = new THREE.Raycaster();
let downAt = null;
canvas.addEventListener('pointerdown', (e) => { downAt = [e.clientX, e.clientY]; });
canvas.addEventListener('pointerup', (e) => {
  if (!downAt || Math.hypot(e.clientX - downAt[0], e.clientY - downAt[1]) > 4) return; // a drag orbits
  const hit = hitAt(e.clientX, e.clientY);
  onPick(hit);
});
canvas.addEventListener('pointermove', (e) => {
  if (e.buttons) return;
  const hit = hitAt(e.clientX, e.clientY);
  if (!app.pick) setStatus(hit ? describeHit(hit) : '');
});

function hitAt(x, y) {
  const rect = canvas.getBoundingClientRect();
  const ndc = new THREE.Vector2(((x - rect.left) / rect.width) * 2 - 1, -((y - rect.top) / rect.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  // Hidden and x-ray parts let clicks through, so faces inside the assembly can be reached.
  const visible = [...app.parts.values()].filter((p) => !p.hidden && !p.transparent).map((p) => p.mesh);
  const hits = raycaster.intersectObjects(visible, false);
  if (!hits.length) return null;
  const h = hits[0];
  const p = app.parts.get(h.object.userData.part);
  return { part: h.object.userData.part, face: p.faceIds[h.faceIndex], triangle: h.faceIndex, point: h.point };
}

function describeHit(hit) {
  const f = app.parts.get(hit.part).faces.get(hit.face);
  const kind = f ? `${f.surface}${f.radius ? ' r=' + f.radius.toFixed(2) : ''}` : 'no face data';
  return `${hit.part} · face ${hit.face} (${kind})`;
}

function setStatus(msg, picking = false) {
  $('status').textContent = msg;
  $('status').className = picking ? 'picking' : '';
  $('status').hidden = !msg;
}

async function onPick(hit) {
  if (!app.pick) {
    selectPart(hit ? hit.part : null);
    return;
  }
  if (!hit) return;
  if (app.pick.stage === 'a') {
    app.pick = { stage: 'b', a: { part: hit.part, face: hit.face } };
    setStatus(`First face: ${describeHit(hit)}. Now click a face on a second part (hide, isolate or x-ray parts to reach it; Esc cancels).`, true);
  } else {
    if (hit.part === app.pick.a.part) { setStatus('That is the same part: click a face on a different part.', true); return; }
    app.pick.b = { part: hit.part, face: hit.face };
    app.pick.stage = 'done';
    setStatus(`Second face: ${describeHit(hit)}`, true);
    await propose();
  }
  paintAll();
}

function startPick() {
  app.pick = { stage: 'a' };
  $('proposal').hidden = true;
  setStatus('Click a face on the first part (Esc cancels).', true);
  paintAll();
}

function cancelPick() {
  app.pick = null;
  $('proposal').hidden = true;
  setStatus('');
  paintAll();
}

async function propose() {
  const { a, b } = app.pick;
  const box = $('proposal');
  box.hidden = false;
  box.innerHTML = '';
  const req = { part_a: a.part, face_a: a.face, part_b: b.part, face_b: b.face };
  try {
    const prop = await api('/api/propose', req);
    const r = prop.relation;
    box.append(text('div', `Proposed: ${r.type} between ${r.parts[0]} and ${r.parts[1]}`));
    box.append(text('div', prop.notes.join(' · '), 'muted small'));
    const sel = typeSelect(r.type);
    sel.id = 'proposal-type';
    const add = button('Add relation', async () => {
      await edit({ op: 'add', ...req, type: sel.value });
      cancelPick();
    }, 'primary');
    add.id = 'proposal-add';
    const row = document.createElement('div');
    row.className = 'row';
    row.append(sel, add, button('Cancel', cancelPick));
    box.append(row);
  } catch (err) {
    box.append(text('div', `Cannot relate these faces: ${err.message}`));
    box.append(button('Pick again', startPick), button('Cancel', cancelPick));
  }
}

// ------------------------------------------------------------------ side panel
function text(tag, content, cls) {
  const el = document.createElement(tag);
  el.textContent = content;
  if (cls) el.className = cls;
  return el;
}

function button(label, onclick, cls) {
  const b = document.createElement('button');
  b.textContent = label;
  b.addEventListener('click', onclick);
  if (cls) b.className = cls;
  return b;
}

function typeSelect(value) {
  const sel = document.createElement('select');
  for (const t of ['congruent', 'concentric', 'screwed']) {
    const o = document.createElement('option');
    o.value = t; o.textContent = t; o.selected = t === value;
    sel.append(o);
  }
  return sel;
}

function relLabel(r) {
  return `${r.type} · ${r.parts[0]} – ${r.parts[1]}`;
}

function renderRelations() {
  const list = $('relations');
  list.innerHTML = '';
  let rels = [...app.state.relations];
  if ($('sort').value === 'confidence') rels.sort((x, y) => x.confidence - y.confidence);
  if ($('only-uncertain').checked) rels = rels.filter((r) => r.uncertain && r.status === 'pending');
  if (!$('show-rejected').checked) rels = rels.filter((r) => r.status !== 'rejected');
  for (const r of rels) {
    const row = document.createElement('div');
    row.className = `rel ${r.status}` + (r.id === app.selectedRel ? ' selected' : '');
    row.dataset.rel = r.id;
    const sw = text('span', '', `swatch ${r.type}`);
    const desc = text('span', relLabel(r), 'desc');
    desc.title = `${r.id}: ${relLabel(r)}, confidence ${r.confidence.toFixed(2)}, source ${r.source} (was ${r.original_source}), ${r.status}`;
    desc.addEventListener('click', () => selectRelation(r.id));
    row.append(sw, desc);
    if (r.uncertain && r.status === 'pending') row.append(text('span', `check ${r.confidence.toFixed(2)}`, 'badge'));
    if (r.status === 'confirmed') row.append(text('span', '✓', 'badge ok'));
    if (r.status === 'rejected') row.append(text('span', '✗', 'badge no'));
    const confirm = button('✓', () => edit({ op: 'confirm', id: r.id }));
    confirm.className = 'confirm'; confirm.title = 'Confirm: this relation is right';
    const reject = button('✗', () => edit({ op: r.status === 'rejected' ? 'reopen' : 'reject', id: r.id }));
    reject.className = 'reject'; reject.title = r.status === 'rejected' ? 'Bring back' : 'Reject: this relation is wrong';
    const sel = typeSelect(r.type);
    sel.className = 'type'; sel.title = 'Change the type';
    sel.addEventListener('change', () => edit({ op: 'set_type', id: r.id, type: sel.value }));
    row.append(sel, confirm, reject);
    list.append(row);
  }
  const c = app.state.relations.filter((r) => r.status !== 'rejected').length;
  const todo = app.state.relations.filter((r) => r.uncertain && r.status === 'pending').length;
  $('relcount').textContent = `${c} kept, ${todo} to check`;
}

function renderParts() {
  const list = $('parts');
  list.innerHTML = '';
  const failure = app.state.failure;
  const threaded = new Set(app.state.threaded);
  for (const [name, p] of app.parts) {
    const row = document.createElement('div');
    row.className = 'part' + (name === app.selectedPart ? ' selected' : '')
      + (failure && failure.unremoved.some((u) => u.part === name) ? ' unremoved' : '');
    row.dataset.part = name;
    const label = text('span', name, 'name');
    label.addEventListener('click', () => selectPart(name));
    const thr = document.createElement('input');
    thr.type = 'checkbox'; thr.className = 'threaded'; thr.checked = threaded.has(name); thr.title = 'Threaded part';
    thr.addEventListener('change', () => edit({ op: 'threaded', part: name, value: thr.checked }));
    const thrLabel = document.createElement('label');
    thrLabel.className = 'small'; thrLabel.append(thr, 'thread');
    const hide = button(p.hidden ? 'show' : 'hide', () => { p.hidden = !p.hidden; refreshView(); });
    hide.className = 'hide';
    const iso = button('isolate', () => isolate([name]));
    iso.className = 'isolate';
    const tr = button(p.transparent ? 'solid' : 'x-ray', () => { p.transparent = !p.transparent; refreshView(); });
    tr.className = 'transp'; tr.title = 'Make this part transparent';
    row.append(label, thrLabel, hide, iso, tr);
    list.append(row);
  }
  $('partcount').textContent = `${app.parts.size}, ${threaded.size} threaded`;
}

function isolate(names) {
  const keep = new Set(names);
  for (const [n, p] of app.parts) p.hidden = !keep.has(n);
  refreshView();
}

function selectPart(name) {
  app.selectedPart = name;
  refreshView();
  if (name) {
    const rels = app.state.relations.filter((r) => r.parts.includes(name) && r.status !== 'rejected');
    setStatus(`${name}: ${rels.length} relation(s)` + (app.state.threaded.includes(name) ? ', threaded' : ''));
  }
}

function selectRelation(id) {
  app.selectedRel = app.selectedRel === id ? null : id;
  refreshView();
  const r = app.state.relations.find((x) => x.id === id);
  if (r && app.selectedRel) setStatus(`${relLabel(r)} · confidence ${r.confidence.toFixed(2)} · ${r.source} · ${r.status}`);
}

function renderFailure() {
  const f = app.state.failure;
  $('failure-title').textContent = app.state.headline.title;
  $('plan-section').hidden = !f;
  const box = $('failure');
  box.innerHTML = '';
  if (!f) {
    box.append(text('div', 'No plan loaded (glare annotate --plan FILE shows where a plan failed).', 'muted small'));
    return;
  }
  if (f.deep_overlaps && f.deep_overlaps.length) {
    // Design variants or broken CAD: two parts in one place. Named first, since they are the
    // likeliest cause of a failure and the fix is to drop one (glare plan --exclude NAME).
    const div = document.createElement('div');
    div.className = 'deep-overlaps';
    div.append(text('div', `${f.deep_overlaps.length} pair(s) overlap deeply at rest (more than 10 % of the smaller part):`, 'small'));
    for (const o of f.deep_overlaps) {
      const link = text('div', o.message, 'link small');
      link.title = 'Show the two parts';
      link.addEventListener('click', () => isolate(o.parts));
      div.append(link);
    }
    box.append(div);
  }
  if (!f.success) {
    box.append(text('div', `${f.removed.length} part(s) removed, then planning stopped; ${f.unremoved.length} part(s) not removed:`));
    for (const u of f.unremoved) {
      const div = document.createElement('div');
      div.className = 'unremoved';
      div.dataset.unremoved = u.part;
      const head = text('div', '');
      const name = text('span', u.part, 'link');
      name.title = 'Show this part with its blockers';
      name.addEventListener('click', () => isolate([u.part, ...u.blockers]));
      head.append(name, document.createTextNode(` — ${u.reason}, state ${u.sdof}`));
      div.append(head);
      const table = document.createElement('table');
      const labels = new Set([...Object.keys(u.blocked_by), ...u.tried.map((t) => t.label)]);
      for (const label of labels) {
        const tr = document.createElement('tr');
        tr.append(text('td', label), text('td', (u.blocked_by[label] || []).join(', ') || 'not blocked (rejected by relations)'));
        table.append(tr);
      }
      if (labels.size) div.append(text('div', 'directions tried → blocked by', 'muted small'), table);
      if (u.relations.length) {
        const rels = text('div', 'relations: ', 'small');
        for (const id of u.relations) {
          const r = app.state.relations.find((x) => x.id === id);
          if (!r) continue;
          const link = text('span', `${r.type} ${r.parts.join('–')}${r.status === 'rejected' ? ' (rejected)' : ''}`, 'link');
          link.addEventListener('click', () => selectRelation(id));
          rels.append(link, document.createTextNode(' '));
        }
        div.append(rels);
      }
      box.append(div);
    }
  }
  const plan = $('plan');
  plan.innerHTML = '';
  plan.append(text('div', f.success ? `Plan: all ${f.removed.length} parts removed.` : `Plan: failed after ${f.removed.length} removal(s).`));
  const table = document.createElement('table');
  for (const s of f.plan.steps) {
    const tr = document.createElement('tr');
    tr.append(text('td', String(s.index)), text('td', s.part), text('td', s.direction.map((x) => x.toFixed(2)).join(', ')),
      text('td', s.primitives.map((p) => p.type).join(' ')));
    table.append(tr);
  }
  plan.append(table);
}

function renderReplan() {
  const r = app.state.replan;
  const box = $('replan-result');
  box.innerHTML = '';
  if (!r) return;
  const div = text('div', `Re-plan (edit version ${r.version}): ${r.success ? 'every part removed' : 'still fails'}; `
    + `validator: ${r.valid ? 'valid' : 'NOT valid'} (${r.seconds.toFixed(1)} s)`, 'verdict ' + (r.success && r.valid ? 'good' : 'bad'));
  div.id = 'replan-verdict';
  div.dataset.success = String(r.success);
  div.dataset.valid = String(r.valid);
  box.append(div);
}

function renderHeader() {
  const s = app.state;
  $('file').textContent = s.file;
  $('savestate').textContent = s.dirty ? `unsaved edits (autosaved to journal) · v${s.version}` : `saved · v${s.version}`;
  $('undo').disabled = !s.can_undo;
  $('redo').disabled = !s.can_redo;
}

function refreshView() {
  renderParts();
  renderRelations();
  paintAll();
  drawRelations();
}

function setState(state) {
  const first = app.state === null;
  app.state = state;
  if (first) for (const m of state.messages) message(m);
  renderHeader();
  renderFailure();
  renderReplan();
  refreshView();
  if (app.review) renderReview();
}

// ------------------------------------------------------------------ review mode
function reviewQueue() {
  const rels = app.state.relations;
  const learned = rels.filter((r) => r.original_source === 'learned');
  return (learned.length ? learned : rels).slice().sort((x, y) => x.confidence - y.confidence).map((r) => r.id);
}

function startReview() {
  // Review x-rays the parts a relation does not involve; remember the person's own settings.
  app.review = { queue: reviewQueue(), pos: 0, xray: new Map([...app.parts].map(([n, p]) => [n, p.transparent])) };
  const firstPending = app.review.queue.findIndex((id) => app.state.relations.find((r) => r.id === id).status === 'pending');
  app.review.pos = Math.max(firstPending, 0);
  $('reviewbox').hidden = false;
  focusReview();
}

function stopReview() {
  for (const [n, was] of app.review.xray) app.parts.get(n).transparent = was;
  app.review = null;
  $('reviewbox').hidden = true;
  refreshView();
}

function focusReview() {
  const id = app.review.queue[app.review.pos];
  app.selectedRel = id || null;
  const r = app.state.relations.find((x) => x.id === id);
  if (r) {
    for (const [n, p] of app.parts) p.transparent = !r.parts.includes(n);
  }
  refreshView();
  renderReview();
}

function renderReview() {
  const box = $('reviewbox');
  const { queue, pos } = app.review;
  const rels = queue.map((id) => app.state.relations.find((r) => r.id === id)).filter(Boolean);
  const done = rels.filter((r) => r.status !== 'pending').length;
  box.innerHTML = '';
  box.append(text('div', `Review: ${done} of ${rels.length} reviewed`, 'muted'));
  box.lastChild.id = 'review-count';
  const r = rels[pos];
  if (r) {
    box.append(text('div', relLabel(r), 'big'));
    box.append(text('div', `confidence ${r.confidence.toFixed(2)} · from ${r.original_source} · ${r.status}`));
  } else box.append(text('div', 'Nothing to review.', 'big'));
  const keys = document.createElement('div');
  keys.className = 'small';
  keys.innerHTML = '<kbd>A</kbd> accept · <kbd>R</kbd> reject · <kbd>N</kbd>/<kbd>→</kbd> next · <kbd>P</kbd>/<kbd>←</kbd> previous · <kbd>Esc</kbd> leave';
  box.append(keys);
}

async function reviewAct(op) {
  const id = app.review.queue[app.review.pos];
  if (!id) return;
  await edit({ op, id });
  reviewStep(1);
}

function reviewStep(delta) {
  const n = app.review.queue.length;
  app.review.pos = Math.min(Math.max(app.review.pos + delta, 0), Math.max(n - 1, 0));
  focusReview();
}

// ------------------------------------------------------------------ controls
$('save').addEventListener('click', save);
$('undo').addEventListener('click', () => edit({ op: 'undo' }));
$('redo').addEventListener('click', () => edit({ op: 'redo' }));
$('add-relation').addEventListener('click', startPick);
$('review').addEventListener('click', () => (app.review ? stopReview() : startReview()));
$('show-all').addEventListener('click', () => { for (const p of app.parts.values()) { p.hidden = false; p.transparent = false; } refreshView(); });
$('explode').addEventListener('input', applyExplode);
$('fit').addEventListener('click', () => frame(sceneCenter, sceneSize * (1 + Number($('explode').value) / 100), new THREE.Vector3(1, -1.4, 0.9)));
$('opacity').addEventListener('input', paintAll);
for (const id of ['sort', 'only-uncertain', 'show-rejected']) $(id).addEventListener('change', renderRelations);
$('replan').addEventListener('click', async () => {
  const b = $('replan');
  b.disabled = true; b.textContent = 'Planning…';
  try { setState(await api('/api/replan', {})); } catch (err) { showError(err); } finally { b.disabled = false; b.textContent = 'Re-plan with these relations'; }
});

async function save() {
  try {
    setState(await api('/api/save', { base_version: app.state.version }));
    message(`Saved ${app.state.file} (the previous version is in ${app.state.file.split('/').pop()}.bak)`);
  } catch (err) { showError(err); }
}

window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT') return;
  const ctrl = e.ctrlKey || e.metaKey;
  if (ctrl && e.key === 's') { e.preventDefault(); save(); return; }
  if (ctrl && e.key === 'z') { e.preventDefault(); edit({ op: 'undo' }); return; }
  if (ctrl && e.key === 'y') { e.preventDefault(); edit({ op: 'redo' }); return; }
  if (e.key === 'Escape') { if (app.pick) cancelPick(); else if (app.review) stopReview(); return; }
  if (!app.review || ctrl) return;
  const k = e.key.toLowerCase();
  if (k === 'a' || k === 'enter') reviewAct('confirm');
  else if (k === 'r' || k === 'delete') reviewAct('reject');
  else if (k === 'n' || k === 'arrowright' || k === ' ') reviewStep(1);
  else if (k === 'p' || k === 'arrowleft') reviewStep(-1);
  else return;
  e.preventDefault();
});

// Another tab may have edited: when this one comes back, take the current state.
window.addEventListener('focus', async () => {
  if (!app.state || app.busy) return;
  const s = await api('/api/state').catch(() => null);
  if (s && s.version !== app.state.version) { setState(s); message('Updated to the edits made in another tab.'); }
});

// For tests and benchmarks: look at a face from outside it (from its axis, for a bore) and
// say where it lies on screen.
window.glare.viewFace = (partName, faceId) => {
  const p = app.parts.get(partName);
  const pos = p.mesh.geometry.attributes.position.array;
  const a = new THREE.Vector3(), b = new THREE.Vector3(), c = new THREE.Vector3();
  let best = null, normal = null, bestArea = -1;
  for (let t = 0; t < p.faceIds.length; t++) {
    if (p.faceIds[t] !== faceId) continue;
    a.fromArray(pos, 9 * t); b.fromArray(pos, 9 * t + 3); c.fromArray(pos, 9 * t + 6);
    const n = b.clone().sub(a).cross(c.clone().sub(a));
    const area = n.length();
    if (area > bestArea) { bestArea = area; best = a.clone().add(b).add(c).divideScalar(3); normal = n.normalize(); }
  }
  if (!best) return null;
  const centre = best.add(p.offset);
  const info = p.faces.get(faceId) || {};
  // A bore is seen from inside: from its axis, where the wall's normal points.
  const distance = info.is_hole && info.radius ? info.radius * 0.9 : sceneSize * 0.8;
  const tilt = new THREE.Vector3(0.03, 0.02, 0).multiplyScalar(distance);
  controls.target.copy(centre);
  // The slight tilt keeps the view defined when the normal is parallel to the camera's up (z).
  camera.position.copy(centre).addScaledVector(normal, distance).add(tilt);
  camera.updateProjectionMatrix();
  controls.update();
  camera.updateMatrixWorld();
  render();
  const s = centre.clone().project(camera);
  const rect = canvas.getBoundingClientRect();
  return { x: rect.left + (s.x + 1) / 2 * rect.width, y: rect.top + (1 - s.y) / 2 * rect.height };
};

// ------------------------------------------------------------------ start
async function start() {
  const [index, buffer, state] = await Promise.all([
    api('/api/scene'), fetch('/api/scene.bin').then((r) => r.arrayBuffer()), api('/api/state'),
  ]);
  window.glare.timing.fetched_ms = performance.now();
  app.scene = index;
  document.title = `GLARE annotator · ${index.name}`;
  buildParts(index, buffer);
  window.glare.timing.built_ms = performance.now();
  resize();
  setState(state);
  requestAnimationFrame(() => {
    window.glare.timing.first_frame_ms = performance.now();
    window.glare.ready = true;
  });
}
start().catch((err) => { message('Could not load the assembly: ' + err.message, true); window.glare.error = err.message; });
