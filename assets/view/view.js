// The 3D view of an armscript plan or run. The `arm` binary computed everything drawn here (the
// data: src/view/data.rs, docs/view.md): the pose of every frame of the arm at each time, the
// collision model's capsules in those frames, the scene's boxes, where each block is. This
// script places the shapes in the frames given, interpolates between two frames, and plays.
//
// For tests and tools, <body> says what the page holds and shows (data-ready, data-frames,
// data-links, data-blocks, data-obstacles, data-segments, data-findings, data-time, data-tool,
// data-held, data-block-positions, data-webgl, data-first-frame-ms), and `#t=12.5` in the URL
// moves the time slider there, as a user's hand would.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const FORMAT = 1;
const scriptStartMs = performance.now();
const data = JSON.parse(document.getElementById('view-data').textContent);
const body = document.body;
const $ = (id) => document.getElementById(id);

// --- The data: frames, and what is where at a time -------------------------------------------

const frames = data.frames;
const perFrame = frames.poses_per_frame; // DH frames 1 to 6, then the tool point
const FLANGE = perFrame - 2;
const TOOL = perFrame - 1;
const count = frames.t.length;
const duration = data.duration_s;

/** The frame index k and the fraction towards k + 1 at time t. */
function frameAt(t) {
  let lo = 0;
  let hi = count - 1;
  if (t <= frames.t[0]) return [0, 0];
  if (t >= frames.t[hi]) return [hi, 0];
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (frames.t[mid] <= t) lo = mid; else hi = mid;
  }
  return [lo, (t - frames.t[lo]) / (frames.t[hi] - frames.t[lo])];
}

const a = { p: new THREE.Vector3(), q: new THREE.Quaternion() };
const b = { p: new THREE.Vector3(), q: new THREE.Quaternion() };

/** Reads pose `pose` of frame k into `out` ({p, q}). */
function readPose(k, pose, out) {
  const o = (k * perFrame + pose) * 7;
  const v = frames.poses;
  out.p.set(v[o], v[o + 1], v[o + 2]);
  out.q.set(v[o + 3], v[o + 4], v[o + 5], v[o + 6]).normalize();
}

/** Pose `pose` at time t, between the two frames around it, into `out` ({p, q}). */
function poseAt(t, pose, out) {
  const [k, f] = frameAt(t);
  readPose(k, pose, out);
  if (f > 0) {
    readPose(k + 1, pose, b);
    out.p.lerp(b.p, f);
    out.q.slerp(b.q, f);
  }
  return out;
}

/** The last entry of `list` (sorted by `key`) at or before t, or the first. */
function lastAt(list, t, key) {
  let found = list[0];
  for (const item of list) if (key(item) <= t) found = item; else break;
  return found;
}

// The statement running at t: the last segment that takes time and has started (a suction
// switch or a log takes none).
const motions = data.segments.filter((s) => s.end > s.start);
const segmentAt = (t) => (motions.length ? lastAt(motions, t, (s) => s.start) : data.segments[0]);
const suctionAt = (t) => data.suction.switches.reduce((on, [at, value]) => (at <= t ? value : on), data.suction.start);

// --- The scene -----------------------------------------------------------------------------

THREE.Object3D.DEFAULT_UP.set(0, 0, 1); // the arm's base frame: z up, mm
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xeef1f4);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 2.2);
sun.position.set(600, -900, 1500);
scene.add(sun);

const material = (color, extra = {}) => new THREE.MeshStandardMaterial({ color, roughness: 0.6, metalness: 0.05, ...extra });
const vec = (xyz) => new THREE.Vector3(xyz[0], xyz[1], xyz[2]);
const reach = data.robot.reach_mm;

if (data.table) {
  const side = 2 * data.table.half_size;
  const top = new THREE.Mesh(new THREE.BoxGeometry(side, side, 10), material(0xd9cbb0));
  top.position.set(0, 0, data.table.z - 5);
  const grid = new THREE.GridHelper(side, Math.round(side / 100), 0x9c8f78, 0xc4b79c);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(0, 0, data.table.z + 0.3);
  scene.add(top, grid);
}

for (const o of data.obstacles) {
  const box = new THREE.BoxGeometry(...o.size);
  const mesh = new THREE.Mesh(box, material(0x3b7dd8, { transparent: true, opacity: 0.45 }));
  mesh.position.copy(vec(o.centre));
  mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(box), new THREE.LineBasicMaterial({ color: 0x1f4f99 })));
  scene.add(mesh);
}

const BLOCK_COLOURS = [0xe8a33d, 0xd45d79, 0x57a773, 0x8e6cc0];
const blocks = data.blocks.map((block, i) => {
  const box = new THREE.BoxGeometry(...block.size).translate(0, 0, block.size[2] / 2);
  const mesh = new THREE.Mesh(box, material(BLOCK_COLOURS[i % BLOCK_COLOURS.length]));
  mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(box), new THREE.LineBasicMaterial({ color: 0x4a3a20 })));
  scene.add(mesh);
  return { block, mesh };
});

/** A capsule (or, flat, a cylinder) from a to b (in its frame's coordinates) of this radius, as a mesh. */
function capsule(shape, color) {
  const from = vec(shape.a);
  const axis = vec(shape.b).sub(from);
  const length = axis.length();
  const geometry = shape.flat
    ? new THREE.CylinderGeometry(shape.radius, shape.radius, length, 40)
    : new THREE.CapsuleGeometry(shape.radius, length, 6, 20);
  const mesh = new THREE.Mesh(geometry, material(color));
  mesh.position.copy(from).addScaledVector(axis, 0.5);
  if (length > 1e-9) mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), axis.normalize());
  return mesh;
}

// Frame 0 is the base (fixed); frames 1 to 6 and the tool point move.
const frameGroups = Array.from({ length: perFrame + 1 }, () => {
  const group = new THREE.Group();
  scene.add(group);
  return group;
});
const LINK_COLOURS = [0x5c6670, 0xe07a2e, 0xc9ced3, 0xe07a2e, 0xc9ced3, 0xe07a2e, 0xc9ced3, 0x30363c];
data.robot.links.forEach((link, i) => frameGroups[link.frame].add(capsule(link, LINK_COLOURS[i % LINK_COLOURS.length])));
const toolGroup = frameGroups[perFrame];
toolGroup.add(new THREE.AxesHelper(30));
let stickShown = null;
let stickMesh = null;

// The tool's path: one vertex per frame, coloured by the kind of motion; a dot at each
// segment's start.
const KIND_COLOURS = { moveL: new THREE.Color(0x1a73e8), moveJ: new THREE.Color(0x9334e6) };
const STILL = new THREE.Color(0x7a8794);
{
  const points = new Float32Array(count * 3);
  const colours = new Float32Array(count * 3);
  for (let k = 0; k < count; k += 1) {
    readPose(k, TOOL, a);
    a.p.toArray(points, 3 * k);
    (KIND_COLOURS[segmentAt(frames.t[k]).kind] || STILL).toArray(colours, 3 * k);
  }
  const path = new THREE.BufferGeometry();
  path.setAttribute('position', new THREE.BufferAttribute(points, 3));
  path.setAttribute('color', new THREE.BufferAttribute(colours, 3));
  scene.add(new THREE.Line(path, new THREE.LineBasicMaterial({ vertexColors: true })));
  const dot = new THREE.SphereGeometry(2.5, 10, 8);
  const dark = new THREE.MeshBasicMaterial({ color: 0x1d2630 });
  for (const s of motions) {
    const mark = new THREE.Mesh(dot, dark);
    mark.position.copy(vec(s.tool_start));
    scene.add(mark);
  }
}

// Findings: a red ball where each happens, a button that goes to its time, a mark on the slider.
{
  const ball = new THREE.SphereGeometry(9, 20, 14);
  const red = new THREE.MeshBasicMaterial({ color: 0xd93025, transparent: true, opacity: 0.55, depthTest: false });
  for (const f of data.findings) {
    const mark = new THREE.Mesh(ball, red);
    mark.position.copy(vec(f.place));
    mark.renderOrder = 2;
    scene.add(mark);
    const button = document.createElement('button');
    button.type = 'button';
    button.className = f.severity;
    const part = f.part ? ` (${f.part})` : '';
    button.textContent = `t = ${f.t.toFixed(3)} s, line ${f.line}: ${f.code}${part}: ${f.message}`;
    button.addEventListener('click', () => setTime(f.t));
    $('findings').append(button);
  }
}

// --- Showing a time ------------------------------------------------------------------------

let now = 0;
const blockPose = { p: new THREE.Vector3(), q: new THREE.Quaternion() };

function setTime(t) {
  now = Math.min(Math.max(t, 0), duration);
  for (let pose = 0; pose < perFrame; pose += 1) {
    poseAt(now, pose, a);
    frameGroups[pose + 1].position.copy(a.p);
    frameGroups[pose + 1].quaternion.copy(a.q);
  }
  const flange = poseAt(now, FLANGE, { p: new THREE.Vector3(), q: new THREE.Quaternion() });
  const inCup = [];
  const positions = [];
  for (const { block, mesh } of blocks) {
    const state = lastAt(block.states, now, (s) => s.t);
    blockPose.p.set(state.pose[0], state.pose[1], state.pose[2]);
    blockPose.q.set(state.pose[3], state.pose[4], state.pose[5], state.pose[6]).normalize();
    if (state.held) {
      // Held: its pose is in the flange frame.
      blockPose.p.applyQuaternion(flange.q).add(flange.p);
      blockPose.q.premultiply(flange.q);
      inCup.push(block.name);
    }
    mesh.position.copy(blockPose.p);
    mesh.quaternion.copy(blockPose.q);
    positions.push(`${block.name} ${blockPose.p.toArray().map((v) => v.toFixed(2)).join(' ')}`);
  }
  const segment = segmentAt(now);
  showStick(segment);
  const tool = poseAt(now, TOOL, a).p;
  const slider = $('time');
  if (Number(slider.value) !== now) slider.value = String(now);
  $('clock').textContent = `${now.toFixed(2)} / ${duration.toFixed(2)} s`;
  const on = suctionAt(now);
  $('suction').textContent = on ? `suction on${inCup.length ? `, holding ${inCup.join(', ')}` : ''}` : 'suction off';
  $('suction').className = on ? 'on' : '';
  const from = segment && segment.called_from ? ` (called at line ${segment.called_from})` : '';
  $('statement').textContent = segment ? `line ${segment.line}${from}: ${segment.statement}` : '';
  $('tool').textContent = `tool  x ${tool.x.toFixed(2)}  y ${tool.y.toFixed(2)}  z ${tool.z.toFixed(2)} mm`;
  body.dataset.time = now.toFixed(4);
  body.dataset.tool = [tool.x, tool.y, tool.z].map((v) => v.toFixed(3)).join(',');
  body.dataset.held = inCup.join(',');
  body.dataset.blockPositions = positions.join('; ');
  body.dataset.line = segment ? String(segment.line) : '';
  redraw();
}

/** The `tool` setting's stick, when the segment has one. */
function showStick(segment) {
  const stick = segment ? segment.stick : null;
  if (JSON.stringify(stick) === stickShown) return;
  stickShown = JSON.stringify(stick);
  if (stickMesh) frameGroups[stickMesh.userData.frame].remove(stickMesh);
  stickMesh = stick ? capsule(stick, 0x30363c) : null;
  if (stickMesh) {
    stickMesh.userData.frame = stick.frame;
    frameGroups[stick.frame].add(stickMesh);
  }
}

// --- Camera, controls, playing -------------------------------------------------------------

const view = $('view');
let renderer = null;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
} catch (e) {
  $('message').hidden = false;
  $('message').textContent = 'This browser cannot draw 3D (WebGL is off or missing): the times, lines and findings still show.';
}
body.dataset.webgl = renderer ? '1' : '0';
const camera = new THREE.PerspectiveCamera(40, 1, 5, 50 * reach);
const controls = new OrbitControls(camera, renderer ? renderer.domElement : view);
if (renderer) {
  renderer.setPixelRatio(window.devicePixelRatio);
  view.append(renderer.domElement);
}

/** The first view: the arm and its work space from the front right, a little above. */
function home() {
  const target = new THREE.Vector3(0.2 * reach, 0, 0.3 * reach);
  camera.position.copy(target).add(new THREE.Vector3(1.2 * reach, -0.95 * reach, 0.6 * reach));
  controls.target.copy(target);
  controls.update();
}

function resize() {
  camera.aspect = window.innerWidth / Math.max(window.innerHeight, 1);
  camera.updateProjectionMatrix();
  if (renderer) renderer.setSize(window.innerWidth, window.innerHeight);
  redraw();
}

// Frames are drawn when something changed (the time, the camera, the window), not all the time.
let pending = false;
function redraw() {
  if (!pending) {
    pending = true;
    requestAnimationFrame(frame);
  }
}

function render() {
  if (renderer) renderer.render(scene, camera);
}

let playing = false;
let last = null;
const playButton = $('play');
function play(on) {
  playing = on && count > 1;
  if (playing && now >= duration) setTime(0);
  playButton.textContent = playing ? 'pause' : 'play';
  last = null;
  redraw();
}

function frame(ms) {
  pending = false;
  if (playing) {
    if (last !== null) setTime(now + ((ms - last) / 1000) * Number($('speed').value));
    last = ms;
    if (now >= duration) play(false); else redraw();
  }
  render();
}

/** `#t=12.5`: the slider to 12.5 s, by the slider's own input event. */
function fromHash() {
  const match = /(?:^#|&)t=([0-9.]+)/.exec(window.location.hash);
  if (!match) return;
  const slider = $('time');
  slider.value = match[1];
  slider.dispatchEvent(new Event('input'));
}

function start() {
  if (data.format !== FORMAT) throw new Error(`this page's data is format ${data.format}, its script reads ${FORMAT}`);
  $('title').textContent = `${data.title}: ${data.source === 'run' ? 'the run, as measured' : 'the plan'}`;
  const slider = $('time');
  slider.max = String(duration);
  slider.addEventListener('input', () => { play(false); setTime(Number(slider.value)); });
  playButton.addEventListener('click', () => play(!playing));
  $('reset').addEventListener('click', home);
  window.addEventListener('keydown', (e) => {
    if (e.key === ' ' && e.target.tagName !== 'BUTTON') { e.preventDefault(); play(!playing); }
  });
  window.addEventListener('resize', resize);
  window.addEventListener('hashchange', fromHash);
  controls.addEventListener('change', redraw);
  const marks = $('marks');
  const mark = (t, className) => {
    const span = document.createElement('span');
    span.className = className;
    span.style.left = `${(100 * t) / Math.max(duration, 1e-9)}%`;
    marks.append(span);
  };
  motions.forEach((s) => mark(s.start, 'segment'));
  data.findings.forEach((f) => mark(f.t, 'finding'));
  Object.assign(body.dataset, {
    frames: String(count),
    links: String(data.robot.links.length),
    blocks: String(data.blocks.length),
    obstacles: String(data.obstacles.length),
    table: data.table ? '1' : '0',
    segments: String(data.segments.length),
    findings: String(data.findings.length),
    source: data.source,
    duration: String(duration),
  });
  resize();
  home();
  setTime(0);
  fromHash();
  // The first frame is drawn at once: from here on the page shows the scene.
  render();
  body.dataset.scriptStartMs = scriptStartMs.toFixed(0);
  body.dataset.firstFrameMs = performance.now().toFixed(0);
  body.dataset.ready = '1';
}

start();
