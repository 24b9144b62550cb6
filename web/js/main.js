// The dashboard: one live session per tab (or ?watch=<id> to watch someone's),
// its mechanism in 3D, live charts, and the controls that send the protocol's
// commands (docs/protocol.md), each answered next to its control. ?token=<token>
// (the URL `flexlab serve` prints) is the server's access token, passed on to
// every REST call and WebSocket. On a server with a rig, the rig panel moves the
// page to a hardware session; there the controls the server refuses are disabled.
// The layout's "system" picks the page's system page: the flexible mechanism
// (MechanismPage, mechanism_page.js: BeamView of layout.scene) or the planar cable robot
// (CablePage, cable_page.js: CableView of layout.cable, thesis ch. 7), each with its own
// view, charts and controls; ?preset=<name> starts the page's session on that
// experiment (e.g. live_feriba3). This file is what they share: the scene, camera and
// orbit, the session, the status, the common controls, recording, exports, the render loop.
//
// A system page (mechanism_page.js documents the interface in full):
//   constructor(ctx)  ctx below: what the page shares (no globals across modules)
//   charts, orbit, title, stiffness, hasAnalysis, dragTarget   its charts and defaults
//   show(on), onLayout(l), onFrame(f, l, x), onStatus(s), draw()
//   torqueChart() → {chart, title}, pulse([fx, fy, fz]) → {node, force}
//   pointerDown(ev, ray) → grabbed, pointerMove(ev, ray), pointerUp(), dragHint()
import * as THREE from "/node_modules/three/build/three.module.js";
import { ControllerForm } from "./controller_form.js";
import { SessionClient, createSession, deleteSession, frameState, progressText, sessionStatus, setAccessToken } from "./protocol.js";
import { RigPanel, timingText } from "./rig_panel.js";
import { fillPresetMenu } from "./preset_menu.js";
import { Analysis } from "./analysis.js";
import { RobustPanel } from "./robust.js";
import { Recording, download, metadataLines } from "./recording.js";
import { attachSlider } from "./slider.js";
import { setUpOrientation } from "./orientation.js";
import { LoopPanel } from "./loop_panel.js";
import { LabPanel } from "./lab_panel.js";
import { MechanismPage } from "./mechanism_page.js";
import { CablePage } from "./cable_page.js";

const $ = (id) => document.getElementById(id);
const DEG = Math.PI / 180;
const debug = (window.__flexlab = { frames: 0, rows: 0, lost: 0, status: null, layout: null, errors: [] });
const params = new URLSearchParams(location.search);
setAccessToken(params.get("token"));

// ---- 3D ----
const canvas = $("view");
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.shadowMap.enabled = true;
renderer.shadowMap.type = THREE.BasicShadowMap;  // one tap: cheap in software GL (headless Chromium)
debug.renderer = renderer;
const scene3 = new THREE.Scene();
scene3.background = new THREE.Color(0xf4f5f7);
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 20);
scene3.add(new THREE.HemisphereLight(0xffffff, 0x666677, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(1, 2, 1.5);
sun.castShadow = true;
sun.shadow.mapSize.set(1024, 1024);
Object.assign(sun.shadow.camera, { left: -1, right: 1, top: 1, bottom: -1, near: 0.1, far: 6 });
scene3.add(sun);
// Depth cues: a floor below the arm's reach (0.5 m) that takes its shadow, and a
// 10 cm grid on it; kept small, as its shadow lookups are most of a frame's cost.
const FLOOR_Y = -0.6;
const floor = new THREE.Mesh(new THREE.PlaneGeometry(1.6, 1.6), new THREE.ShadowMaterial({ opacity: 0.2 }));
floor.rotation.x = -Math.PI / 2;
floor.position.y = FLOOR_Y;
floor.receiveShadow = true;
scene3.add(floor);
debug.floor = floor;
const grid = new THREE.GridHelper(1.6, 16, 0xbbbbbb, 0xdddddd);
grid.position.y = FLOOR_Y + 1e-4;
scene3.add(grid);

// Orbit camera: drag on what no page grabs turns, wheel zooms, about the page's
// default (page().orbit: the mechanism's centre, or looking down on the cable robot's plane).
const orbit = { az: 0.6, el: 0.35, r: 1.6, target: new THREE.Vector3(0, 0.25, 0.25) };
let dirty3d = true;  // the 3D view needs a redraw
function placeCamera() {
  dirty3d = true;
  const { az, el, r, target } = orbit;
  camera.position.set(target.x + r * Math.cos(el) * Math.sin(az), target.y + r * Math.sin(el), target.z + r * Math.cos(el) * Math.cos(az));
  camera.lookAt(target);
}
function resize() {
  dirty3d = true;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
window.addEventListener("resize", resize);

// ---- session ----
let client = null, layout = null, lastStatus = null, control = false, sessionId = "", form = null;
let hardware = false;     // the session drives the server's rig (layout.rig)
let own = null;           // {id, key}: the session this page created (deleted when it moves to another)
let poseSource = "";      // what the 3D view draws: "true", "estimate", "measured" or "none"
const NOT_ON_RIG = "not on a real rig";
const HISTORY_S = 60;  // [s] kept by every live chart (its span select shows the last 10, 30 or 60)
let system = "";  // what the page shows: "mechanism" or "cable_robot" (layout.system)
const systemOf = (l) => l.system ?? "mechanism";
// What a system page shares with the page (see the header).
const ctx = {
  scene3, camera, canvas, debug, $,
  send: (cmd) => client.send(cmd),        // the session's command → Promise (its ack)
  reply,                                  // (el, promise) → Promise<bool>: a command's answer shown in el
  markDirty: () => { dirty3d = true; },   // the 3D view needs a redraw
  isControl: () => control,
  isHardware: () => hardware,
  layout: () => layout,                   // the session's layout (null until it arrives)
  historySeconds: HISTORY_S,              // [s] kept by every live chart
  spanSeconds: () => Number($("chart-span").value),  // [s] the charts show
  showPoseSource,                         // (source, text): what the 3D view draws, in the overlay
  showReference,                          // (ref [rad]): the session's reference on the slider
  freezeCharts,                           // (on): the page's charts frozen or scrolling
  resubscribe: () => resubscribe(),       // → Promise: the frames carry the page's columns now
};
const pages = { mechanism: new MechanismPage(ctx), cable_robot: new CablePage(ctx) };
const page = () => pages[system] ?? pages.mechanism;  // the system page shown
const allCharts = () => Object.values(pages).flatMap((p) => p.charts);
const recording = (debug.recording = new Recording());
const analysis = (debug.analysis = new Analysis($("bode-mag"), $("bode-phase"), $("poles")));
const loopPanel = (debug.loopPanel = new LoopPanel($("loop-info"), analysis));
// The robust-control panel: designs of the ch. 5 experiments, and the family and Hankel
// plots of the session's mechanism at its present angle (as the Bode analysis).
const robust = (debug.robustPanel = new RobustPanel($("robust"),
  () => (layout ? { mechanism: layout.mechanism, q: debug.q ?? Math.PI / 2 } : null), (debug.robust = {})));

function setConnection(state, detail) {
  $("connection").textContent = detail ? `${state}: ${detail}` : state;
  $("connection").className = state === "open" ? "ok" : state === "failed" ? "error" : "warn";
}

/** Shows a command's answer in el; resolves to true (acked) or false (refused, shown). */
function reply(el, promise) {
  el.textContent = "…";
  el.className = "reply";
  return promise.then(() => { el.textContent = "✓"; el.className = "reply ok"; return true; },
    (e) => {
      // The detail usually starts with the field already ("spec.R: must be > 0").
      el.textContent = !e.field || !e.detail || e.detail.startsWith(e.field) ? (e.detail ?? String(e)) : `${e.field}: ${e.detail}`;
      el.className = "reply error";
      return false;
    });
}
const command = (replyId, cmd) => reply($(replyId), client.send(cmd));

// The controls a hardware session refuses (docs/protocol.md §5): disabled, with a tooltip.
function setHardware(on) {
  hardware = debug.hardware = on;
  for (const id of ["pause", "step", "speed", "force", "plant"]) {
    $(id).disabled = on;
    $(id).title = on ? NOT_ON_RIG : "";
  }
  for (const el of $("force").querySelectorAll("input, button")) el.title = on ? NOT_ON_RIG : "";
  for (const el of $("plant").querySelectorAll("input, button")) el.title = on ? NOT_ON_RIG : "";
  showDragHint();
}
function showDragHint() {
  const what = page().dragTarget;
  canvas.title = hardware ? `turn: drag; pulling ${what}: ${NOT_ON_RIG}` : "";
  $("drag-hint").textContent = hardware ? `pulling ${what}: ${NOT_ON_RIG}` : page().dragHint();
}
// What the 3D view draws ("true", "estimate", "measured" or "none"), said in the overlay.
function showPoseSource(source, text) {
  if (source === poseSource) return;
  poseSource = debug.poseSource = source;
  $("pose-source").textContent = text;
}

// The page shows one system: the other's controls, charts and view are hidden
// (the cable robot has no scene, modes, Bode analysis or plant overrides: the
// note #cable-note says why), and the camera moves to the system's default.
let stiffnessEdited = false;
$("stiffness").addEventListener("input", () => { stiffnessEdited = true; });
function setSystem(sys) {
  if (sys === system) return;
  system = debug.system = sys;
  const shown = page();
  for (const p of Object.values(pages)) p.show(p === shown);
  resetOrbit();
  if (!stiffnessEdited) $("stiffness").value = shown.stiffness;  // the drag's default [N/m]
  if (allCharts().some((c) => c.frozen)) {
    allCharts().forEach((c) => c.freeze(false));
    $("freeze").textContent = "freeze charts";
  }
  form?.setSystem(sys);
  document.title = shown.title;
  showDragHint();
  dirty3d = true;
}
// The camera at the page's default.
function resetOrbit() {
  const o = page().orbit;
  Object.assign(orbit, { az: o.az, el: o.el, r: o.r });
  orbit.target.set(...o.target);
  placeCamera();
}

function onLayout(l) {
  layout = debug.layout = l;
  if (Boolean(l.rig) !== hardware) setHardware(Boolean(l.rig));
  rig.setSession(sessionId, hardware);
  setSystem(systemOf(l));  // first: the system's chart containers must be shown before charts are made in them
  page().onLayout(l);
  resubscribe();
  form?.setSensors(l.columns.filter((c) => c.startsWith("y.")).map((c) => c.slice(2)));
  showTorqueLimits();
  if (recording.active) stopRecording("a new run began");
}

// Dashed lines at the rig's saturation (layout.torque_limit) and the controller's own limit.
function showTorqueLimits() {
  const lims = [];
  const rig = layout?.torque_limit?.[0];
  if (rig) lims.push(-rig, rig);
  const c = lastStatus?.controller?.torque_limit;
  if (typeof c === "number" && c > 0 && c !== rig) lims.push(-c, c);
  const { chart, title } = page().torqueChart();
  chart?.setLimits(lims);
  chart?.setTitle(lims.length ? `${title} (limits ±${[...new Set(lims.filter((v) => v > 0))].join(", ±")} N·m, dashed)` : title);
}

// The reference slider follows the session's reference (a preset or another tab may change it).
let shownRef = null, refEditing = false;
$("ref").addEventListener("input", () => { refEditing = true; });
function showReference(ref) {
  const deg = Math.round(ref / DEG * 10) / 10;
  if (deg === shownRef || refEditing) return;
  shownRef = deg;
  $("ref").value = String(deg);
  $("ref-value").textContent = `${deg}°`;
}

function onStatus(s) {
  lastStatus = debug.status = s;
  rig.status(s);
  showTiming(s);
  showTorqueLimits();
  $("state").textContent = s.state + (s.error ? ` — ${s.error}` : "");
  $("state").className = s.state === "running" ? "ok" : s.state === "paused" ? "" : "error";
  $("speed").value = String(s.speed);
  if (document.activeElement !== $("spec")) $("spec").value = JSON.stringify(s.controller, null, 1);
  form?.show(s.controller);
  showPlant(s.plant_overrides);
  showEnvelope(s.envelope);
  // The system's own panels (the step table, the lap table), then the shared lab sheet.
  const p = pages[system];
  if (!p) return;  // (no layout yet)
  p.onStatus(s);
  labPanel.show(s.lab);
  if (p.hasAnalysis) loopPanel.controllerChanged(s.controller, sessionId);
}
// status.envelope (server/state_envelope.h): the arm far from its reference for seconds, or
// the structure bent beyond what it survives. The simulation goes on; the banner offers a reset.
function showEnvelope(e) {
  $("envelope").hidden = !e;
  if (e) $("envelope-what").textContent = `${e.what} (since t = ${e.t.toFixed(2)} s). The controller does not hold the arm: ` +
    (lastStatus?.preset ? `restart ${lastStatus.preset} (its own controller), then try other gains.` : "reset, then try other gains.");
  $("envelope-reset").textContent = lastStatus?.preset ? "restart the preset" : "reset the run";
}

function onFrame(f, l) {
  debug.frames++;
  debug.firstFrameMs ??= performance.now();  // [ms] from the navigation's start (page load to first frame)
  debug.frame = f;
  debug.t = f.t;  // the session's simulated time [s]
  debug.rows += f.rows;
  debug.lost += f.lost;
  // The frame's state: what layout.state_source says it is (true, the controller's
  // estimate, or the measured state of a rig that measures every state).
  const x = l && f.stateSize === l.state_labels.length ? f.state : null;
  if (!l || systemOf(l) !== system) return;  // no layout yet, or the last frames of a run of the other system
  page().onFrame(f, l, x);
  frameTail(f);
}

// What every frame does, whichever the system: charts, the recording, the clock.
function frameTail(f) {
  page().charts.forEach((c) => c.push(f));
  if (recording.active) {
    recording.push(f);
    $("record-state").textContent = `${recording.seconds().toFixed(1)} s`;
    if (!recording.active) stopRecording("window full");
  }
  $("clock").textContent = `t = ${f.t.toFixed(3)} s · ×${f.realTimeFactor.toFixed(2)} real time · ${frameState(f.flags)}`;
}

// Connects the page to a session: a control connection with its key (created is the
// POST's answer) or, without, a watch connection to id. The previous one is closed.
function attach(id, created) {
  client?.close();
  if (recording.active) stopRecording("the page moved to another session");
  sessionId = debug.session = id;
  control = Boolean(created);
  layout = lastStatus = null;
  const onRig = Boolean(created?.status?.rig);  // a watcher learns it from the layout
  if (onRig !== hardware) setHardware(onRig);
  rig.setSession(id, onRig);
  $("lag").textContent = $("timing").textContent = $("pose-source").textContent = "";
  poseSource = "";
  if (control) {
    $("share").href = `${location.origin}/?watch=${id}`;
    $("share").textContent = "share (watch) link";
  } else {
    $("share").textContent = "watching (read-only)";
  }
  document.body.classList.toggle("watching", !control);
  client = new SessionClient(control ? created.ws : `/ws/sessions/${encodeURIComponent(id)}`, {
    onConnection: setConnection, onLayout, onStatus, onFrame,
    onLag: (m) => { $("lag").textContent = `lagged: ${m.lost} samples not received`; },
  });
}

// The page moves to a hardware session it created; the simulated one it made before is deleted.
async function onHardwareSession(created) {
  const old = own;
  own = { id: created.id, key: created.control_key };
  attach(created.id, created);
  if (old) await deleteSession(old.id, old.key).catch(() => {});
}
const rig = (debug.rigPanel = new RigPanel($("rig"), $("estop"), { send: (c) => client.send(c), onSession: onHardwareSession }));
const labPanel = (debug.labPanel = new LabPanel($("lab"), (c) => client.send(c), () => lastStatus));
setUpOrientation($("orientation"), $("orientation-close"), $("help"));

// The session's timing (status.timing) in the header, for every session.
function showTiming(s) {
  if (s.id === sessionId && s.timing) $("timing").textContent = `timing: ${timingText(s.timing)}`;
}

// Status snapshots once a second (docs/protocol.md §3.3: the timing and the rig's
// counters change without a status message): GET /api/sessions/{id}.
let polling = false;
setInterval(async () => {
  if (!sessionId || polling || document.hidden) return;
  polling = true;
  try {
    const s = await sessionStatus(sessionId);
    debug.polled = s;
    rig.status(s);
    showTiming(s);
    if (!rig.root.hidden) await rig.refresh();
  } catch { /* the next poll tries again; the WebSocket shows the connection */ } finally {
    polling = false;
  }
}, 1000);

async function start() {
  form = new ControllerForm($("controller"), (c, opts) => client.send(c, opts));
  const rigKnown = rig.refresh().catch((e) => debug.errors.push(`GET /api/rig: ${e.message}`));
  if (params.get("watch")) {
    attach(params.get("watch"), null);
  } else {
    const s = await createSession({ preset: params.get("preset") || "live_lshape" });
    own = { id: s.id, key: s.control_key };
    attach(s.id, s);
  }
  // The thesis experiments, each runnable live (GET /api/experiments).
  const presets = (debug.presets = await (await fetch("/api/experiments")).json());
  await rigKnown;
  fillPresetMenu($("preset"), presets, Boolean(rig.url));
  rig.setPresets(presets);
  robust.setExperiments(presets);
  await labPanel.fill();
}

// ---- controls ----
$("ref").addEventListener("change", () => {
  $("ref-value").textContent = `${$("ref").value}°`;
  command("ref-reply", { cmd: "set_reference", value: Number($("ref").value) * DEG, ramp: 0 }).finally(() => { refEditing = false; });
});
for (const [id, delta] of [["ref-minus", -5], ["ref-plus", 5]]) {
  $(id).addEventListener("click", () => {
    $("ref").value = String(Number($("ref").value) + delta);
    $("ref").dispatchEvent(new Event("change"));
  });
}
$("preset").addEventListener("change", () => {
  if (!$("preset").value) return;
  const [name, run] = JSON.parse($("preset").value);
  command("preset-reply", { cmd: "preset", name, run });
});
$("pause").addEventListener("click", () => command("run-reply", { cmd: lastStatus?.state === "paused" ? "resume" : "pause" }));
$("reset").addEventListener("click", () => command("run-reply", { cmd: "reset" }));
// A reset keeps the controller that lost the arm: the banner restarts the preset (its own
// controller and plant), or resets an experiment given whole.
$("envelope-reset").addEventListener("click", () => command("run-reply", lastStatus?.preset
  ? { cmd: "preset", name: lastStatus.preset, run: lastStatus.run } : { cmd: "reset" }));
$("step").addEventListener("click", () => command("run-reply", { cmd: "step", count: 10 }));
$("speed").addEventListener("change", () => command("run-reply", { cmd: "speed", value: Number($("speed").value) }));
$("apply-spec").addEventListener("click", () => {
  let spec;
  try { spec = JSON.parse($("spec").value); } catch (e) { $("spec-reply").textContent = `not JSON: ${e.message}`; $("spec-reply").className = "reply error"; return; }
  // A μ design takes seconds: its D-K iterations (progress messages) shown until the answer.
  reply($("spec-reply"), client.send({ cmd: "set_controller", spec }, { onProgress: (e) => { $("spec-reply").textContent = progressText(e); } }));
});
// The plant form: each field one override; a slider release or the gravity box
// sends that override alone (set_plant merges), "apply" sends them all; the fields
// show the session's overrides (a preset's too) unless being edited.
const PLANT = [["E", "E_scale", 0.5, 1.5, 0.01], ["rho", "rho_scale", 0.5, 1.5, 0.01],
  ["length", "length_scale", 0.8, 1.2, 0.005], ["damping", "damping_scale", 0, 20, 0.1]];
const plantOverride = (id, key) => (key === "damping_scale"
  ? { damping_scale: Number($(id).value), zero_damping: false }  // a damping slider means damping
  : { [key]: Number($(id).value) });
const sendPlant = (overrides) => command("plant-reply", { cmd: "set_plant", overrides }).finally(() => { plantEditing = false; });
let plantEditing = false;
$("plant").addEventListener("input", () => { plantEditing = true; });
$("apply-plant").addEventListener("click", () => sendPlant(Object.assign({ zero_gravity: !$("gravity").checked },
  ...PLANT.map(([id, key]) => plantOverride(id, key)))));
$("gravity").addEventListener("change", () => sendPlant({ zero_gravity: !$("gravity").checked }));
// The structure's damping: the mechanism file's, or lshape_damped.json's Rayleigh α, β
// (read from the server's copy of that file: GET /api/mechanisms/lshape_damped).
let dampedStructure = null;  // {alpha, beta} once read
const dampedRayleigh = () => (dampedStructure ? Promise.resolve(dampedStructure)
  : fetch("/api/mechanisms/lshape_damped").then((r) => (r.ok ? r.json() : Promise.reject(new Error(`lshape_damped: HTTP ${r.status}`))))
    .then((m) => { dampedStructure = m.config.damping; return dampedStructure; }));
$("structure").addEventListener("change", () => {
  plantEditing = true;
  const pick = $("structure").value;
  const overrides = pick === "lshape_damped"
    ? dampedRayleigh().then((d) => ({ rayleigh_alpha: d.alpha, rayleigh_beta: d.beta }))
    : Promise.resolve({ rayleigh_alpha: null, rayleigh_beta: null });
  overrides.then(sendPlant, (e) => { plantEditing = false; $("plant-reply").textContent = e.message; $("plant-reply").className = "reply error"; });
});
for (const [id, key, min, max, step] of PLANT) {
  attachSlider($(id), { min, max, step, onRelease: () => sendPlant(plantOverride(id, key)) });
}
function showPlant(o) {
  if (!o || plantEditing) return;
  for (const [id, key] of PLANT) $(id).value = String(key === "damping_scale" && o.zero_damping ? 0 : o[key]);
  $("gravity").checked = !o.zero_gravity;
  const custom = o.rayleigh_alpha != null || o.rayleigh_beta != null;
  const damped = custom && dampedStructure && o.rayleigh_alpha === dampedStructure.alpha && o.rayleigh_beta === dampedStructure.beta;
  $("structure").value = !custom ? "" : damped ? "lshape_damped" : "custom";
  if (custom && !dampedStructure) dampedRayleigh().then(() => showPlant(o), () => {});
  for (const [id] of PLANT) $(id).dispatchEvent(new Event("sync"));
}
// A force pulse [N]: on a node of the mechanism, or on the cable robot's disc (node 1) in its plane.
$("apply-force").addEventListener("click", () => {
  const { node, force } = page().pulse([Number($("fx").value), Number($("fy").value), Number($("fz").value)]);
  command("force-reply", { cmd: "apply_force", node, force, duration: Number($("duration").value) });
});
function freezeCharts(on) {
  page().charts.forEach((c) => c.freeze(on));
  $("freeze").textContent = on ? "scroll charts" : "freeze charts";
}
$("freeze").addEventListener("click", () => freezeCharts(!page().charts[0]?.frozen));
$("chart-span").addEventListener("change", () => allCharts().forEach((c) => c.setSpan(Number($("chart-span").value))));
function downloadCanvas(c, name) {
  const a = document.createElement("a");
  a.href = c.toDataURL("image/png");
  a.download = name;
  a.click();
}
$("png").addEventListener("click", () => downloadCanvas(canvas, `${exportName()}-view.png`));
// The camera back to the system's default.
$("reset-view").addEventListener("click", resetOrbit);
// Keyboard shortcuts on a control connection, outside the form fields: Space pause /
// resume, "." ten periods, R reset, + / − the reference ±5° (the buttons' titles say so).
const SHORTCUTS = { " ": "pause", ".": "step", r: "reset", R: "reset", "+": "ref-plus", "=": "ref-plus", "-": "ref-minus" };
document.addEventListener("keydown", (ev) => {
  const t = ev.target;
  if (ev.ctrlKey || ev.metaKey || ev.altKey || !control) return;
  if (t instanceof HTMLElement && (t.isContentEditable || /^(INPUT|SELECT|TEXTAREA|BUTTON|SUMMARY|A)$/.test(t.tagName))) return;
  const id = SHORTCUTS[ev.key];
  if (!id || $(id).disabled || $(id).offsetParent === null) return;
  ev.preventDefault();
  $(id).click();
});
// What an export is, for its file name: "flexlab-live_lshape-lqr-20261224T120501".
function exportName() {
  const safe = (s) => String(s || "").replace(/[^A-Za-z0-9_+.-]/g, "_");
  const when = new Date().toISOString().slice(0, 19).replace(/[-:]/g, "");
  return ["flexlab", safe(layout?.preset || sessionId), safe(lastStatus?.controller?.type), when].filter(Boolean).join("-");
}
// The charts (live ones, then the Bode plots if loaded) stacked into one image, each under its title.
$("png-charts").addEventListener("click", () => {
  const withAnalysis = page().hasAnalysis;
  const parts = [...page().charts.map((c) => [c.plot.root.querySelector(".u-title")?.textContent ?? "", c.plot.ctx.canvas]),
    ...(withAnalysis ? analysis.canvases() : []).map((cv, i) => [i ? "Bode phase" : "Bode magnitude", cv]),
    ...(withAnalysis ? robust.canvases() : [])];
  const out = document.createElement("canvas");
  out.width = Math.max(...parts.map(([, cv]) => cv.width));
  out.height = parts.reduce((h, [, cv]) => h + cv.height + 24, 0);
  const ctx = out.getContext("2d");
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.fillStyle = "#222";
  ctx.font = "16px system-ui, sans-serif";
  let y = 0;
  for (const [title, cv] of parts) {
    ctx.fillText(title, 8, y + 18);
    ctx.drawImage(cv, 0, y + 24);
    y += cv.height + 24;
  }
  downloadCanvas(out, `${exportName()}-charts.png`);
});
// What the frames carry (docs/protocol.md §5 subscribe): the system page's columns, as
// float32 (what its charts, 3D view and panels read); while recording, every column as
// float64 (the recording's export carries them all). Resolves once the ack is in: the
// frames after it carry the new list.
function resubscribe() {
  if (!client || !layout) return Promise.resolve();
  const all = recording.active || recordingStarts;
  return client.subscribe(all ? null : page().columns(layout), all ? "float64" : "float32")
    .then((r) => { debug.subscription = r; }, (e) => { debug.subscribeError = e; });
}
let recordingStarts = false;
function stopRecording(why) {
  const was = recording.active;
  recording.stop();
  if (was) resubscribe();
  $("record").textContent = "record";
  $("record-state").textContent = `${recording.seconds().toFixed(2)} s recorded (${recording.rows} samples)` +
    (recording.meta.lost ? `, ${recording.meta.lost} lost to lag` : "") + (why ? `, ${why}` : "");
  $("record-csv").disabled = $("record-json").disabled = recording.rows === 0;
}
$("record").addEventListener("click", async () => {
  if (recording.active) return stopRecording("");
  if (!layout || recordingStarts) return;
  recordingStarts = true;
  await resubscribe();  // every column, float64, from the next frame on
  recordingStarts = false;
  if (!layout) return;
  recording.start(layout, Number($("record-window").value), { session: sessionId, mechanism: layout.mechanism, started: new Date().toISOString(),
    controller: lastStatus?.controller ?? null, plant_overrides: lastStatus?.plant_overrides ?? null });
  if (recording.shortened) $("record-state").textContent = `window shortened to ${(recording.maxRows * layout.Ts).toFixed(1)} s (memory)`;
  $("record").textContent = "stop";
  $("record-csv").disabled = $("record-json").disabled = true;
});
function exportRecording(ext, make) {
  try {
    download(`${exportName()}-recording.${ext}`, make());
  } catch (e) {
    $("record-state").textContent = `${ext.toUpperCase()} export failed: ${e.message}`;
  }
}
$("record-csv").addEventListener("click", () => exportRecording("csv", () => recording.csv()));
$("record-json").addEventListener("click", () => exportRecording("json", () => recording.json()));
$("load-bode").addEventListener("click", async () => {
  const q = debug.q ?? Math.PI / 2;
  $("bode-info").textContent = "…";
  try {
    const j = await analysis.load(layout.mechanism, q, ["q", $("u-pick").value]);
    debug.bode = { points: j.omega_rad_s.length, poles: j.poles.length, shown: analysis.drawPoles(Number($("pole-radius").value)),
      raw_phase: j.outputs.map((o) => o.phase_deg), phase: analysis.phases() };
    $("bode-info").textContent = `at q = ${(q / DEG).toFixed(1)}°: ${j.poles.length} poles; input ${j.input}`;
  } catch (e) {
    $("bode-info").textContent = `Bode: ${e.message}`;
  }
});
$("load-loop").addEventListener("click", () => loopPanel.load(sessionId));
$("pole-radius").addEventListener("change", () => {
  const shown = analysis.drawPoles(Number($("pole-radius").value));
  if (debug.bode) debug.bode.shown = shown;
});
// The server's last 10 s (every column, its units row), under the same metadata lines as a recording.
$("csv").addEventListener("click", async () => {
  const res = await fetch(`/api/sessions/${encodeURIComponent(sessionId)}/telemetry?format=csv&units=row`);
  if (!res.ok) {
    const e = await res.json().catch(() => ({}));
    $("record-state").textContent = `CSV: ${res.status} ${e.detail ?? e.error ?? ""}`;
    return;
  }
  const meta = { session: sessionId, preset: layout?.preset, run: layout?.run, Ts: layout?.Ts, exported: new Date().toISOString(),
    controller: lastStatus?.controller ?? null, plant_overrides: lastStatus?.plant_overrides ?? null };
  download(`${exportName()}-last-10s.csv`, new Blob([metadataLines(meta), await res.blob()], { type: "text/csv" }));
});

// The pointer: the page's system page grabs what it can drag (a node, the disc: a spring
// pull, released on pointer up); a press on anything else turns the view.
const ray = new THREE.Raycaster(), mouse = new THREE.Vector2();
let dragger = null, turning = null;  // the page dragging, or {x, y [px], az, el [rad]} at the press
function toMouse(ev) {
  const r = canvas.getBoundingClientRect();
  mouse.set(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
  ray.setFromCamera(mouse, camera);
}
canvas.addEventListener("pointerdown", (ev) => {
  toMouse(ev);
  if (page().pointerDown(ev, ray)) dragger = page();
  else turning = { x: ev.clientX, y: ev.clientY, az: orbit.az, el: orbit.el };
  canvas.setPointerCapture(ev.pointerId);
});
canvas.addEventListener("pointermove", (ev) => {
  if (turning) {
    orbit.az = turning.az - (ev.clientX - turning.x) * 0.01;
    orbit.el = Math.max(-1.4, Math.min(1.4, turning.el + (ev.clientY - turning.y) * 0.01));
    placeCamera();
  } else if (dragger) {
    toMouse(ev);
    dragger.pointerMove(ev, ray);
  }
});
canvas.addEventListener("pointerup", () => {
  dragger?.pointerUp();
  dragger = null;
  turning = null;
});
canvas.addEventListener("wheel", (ev) => {
  ev.preventDefault();
  orbit.r = Math.max(0.3, Math.min(6, orbit.r * Math.exp(ev.deltaY * 0.001)));
  placeCamera();
}, { passive: false });

// Frame timing of the page itself (docs/performance.md): the last 600 frame intervals.
// The 3D view is redrawn when something in it changed (a frame's poses, the
// camera, the size), the charts when they got rows: idle frames cost nothing.
const frameTimes = (debug.frameTimes = []), drawTimes = (debug.drawTimes = []);
let lastRender = 0, lastDraw3d = 0;
function render(now) {
  if (lastRender) {
    frameTimes.push(now - lastRender);
    if (frameTimes.length > 600) frameTimes.shift();
  }
  lastRender = now;
  const t0 = performance.now();
  page().draw();
  if (dirty3d) {
    renderer.render(scene3, camera);
    dirty3d = false;
    if (lastDraw3d) drawTimes.push(now - lastDraw3d);
    if (drawTimes.length > 600) drawTimes.shift();
    lastDraw3d = now;
  }
  debug.renderMs = performance.now() - t0;
  debug.chartPoints = page().charts.length ? page().charts[0].n : 0;
  requestAnimationFrame(render);
}
/** Closes the session's WebSocket (it reconnects by itself): what the page does while it is down. */
debug.dropConnection = () => client.ws.close();

window.addEventListener("error", (e) => debug.errors.push(String(e.message)));
resize();
placeCamera();
requestAnimationFrame(render);
start().catch((e) => { setConnection("failed", e.message); debug.errors.push(e.message); });
