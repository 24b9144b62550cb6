// The dashboard: one live session per tab (or ?watch=<id> to watch someone's),
// its mechanism in 3D, live charts, and the controls that send the protocol's
// commands (docs/protocol.md), each answered next to its control. ?token=<token>
// (the URL `flexlab serve` prints) is the server's access token, passed on to
// every REST call and WebSocket. On a server with a rig, the rig panel moves the
// page to a hardware session; there the controls the server refuses are disabled.
import * as THREE from "/node_modules/three/build/three.module.js";
import { BeamView } from "./beam_view.js";
import { LiveChart } from "./charts.js";
import { ControllerForm } from "./controller_form.js";
import { ModeAnimator } from "./modes.js";
import { SessionClient, createSession, deleteSession, frameState, sessionStatus, setAccessToken } from "./protocol.js";
import { RigPanel, timingText } from "./rig_panel.js";
import { Analysis } from "./analysis.js";
import { Recording, download } from "./recording.js";
import { attachSlider } from "./slider.js";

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
let view = null;

// Orbit camera: drag on empty space turns, wheel zooms, about the mechanism's centre.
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
let refOffset = null;  // reference − q [rad], for the reference ghost
let lastLook = "";     // what the 3D view showed last (time, exaggeration, reference)
let client = null, layout = null, lastStatus = null, control = false, sessionId = "", form = null, modes = null;
let hardware = false;     // the session drives the server's rig (layout.rig)
let own = null;           // {id, key}: the session this page created (deleted when it moves to another)
let poseSource = "";      // what the 3D view draws: "true", "estimate", "measured" or "none"
const NOT_ON_RIG = "not on a real rig";
const charts = (debug.charts = []);
const recording = (debug.recording = new Recording());
const analysis = new Analysis($("bode-mag"), $("bode-phase"), $("poles"));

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

// A chart's column for a state label: the true state (a simulated rig), else the
// measurement, else the estimate (a hardware session has no true.* columns).
function pickColumn(l, label) {
  return ["true.", "y.", "est."].map((p) => p + label).find((c) => l.columns.includes(c)) ?? `true.${label}`;
}
const SOURCE = { "true.": "", "y.": " measured", "est.": " estimated" };
const sourceOf = (column) => SOURCE[column.slice(0, column.indexOf(".") + 1)] ?? "";

// The controls a hardware session refuses (docs/protocol.md §5): disabled, with a tooltip.
function setHardware(on) {
  hardware = debug.hardware = on;
  for (const id of ["pause", "step", "speed", "force", "plant"]) {
    $(id).disabled = on;
    $(id).title = on ? NOT_ON_RIG : "";
  }
  for (const el of $("force").querySelectorAll("input, button")) el.title = on ? NOT_ON_RIG : "";
  for (const el of $("plant").querySelectorAll("input, button")) el.title = on ? NOT_ON_RIG : "";
  canvas.title = on ? `turn: drag; pulling a node: ${NOT_ON_RIG}` : "";
  $("drag-hint").textContent = on ? `pulling a node: ${NOT_ON_RIG}` : "drag a node to pull it";
}

function onLayout(l) {
  layout = debug.layout = l;
  if (Boolean(l.rig) !== hardware) setHardware(Boolean(l.rig));
  rig.setSession(sessionId, hardware);
  if (!view) {
    view = new BeamView(scene3, l.scene);
    modes = new ModeAnimator(l.scene);
    view.exaggeration = Number($("exaggeration").value);
  }
  const Ts = l.Ts;
  if (!$("u-pick").options.length) {
    const us = l.state_labels.filter((s) => /^u\d+$/.test(s));
    $("u-pick").replaceChildren(...us.map((u) => new Option(u, u, u === "u25", u === "u25")));
  }
  if (!charts.length) {
    charts.push(new LiveChart($("chart-q"), "joint angle", [
      { label: "q [deg]", column: "true.q", scale: 1 / DEG, stroke: "#2060c0" },
      { label: "reference [deg]", column: "ref.0", scale: 1 / DEG, stroke: "#c04040" }], 10, Ts, "deg", 0.01));
    charts.push(new LiveChart($("chart-tau"), "motor torque", [
      { label: "τ [N·m]", column: "tau.0", stroke: "#208040" },
      { label: "command [N·m]", column: "cmd.0", stroke: "#a0a0a0" }], 10, Ts, "N·m", 0.01));
    charts.push(new LiveChart($("chart-u"), "elastic DOF", [
      { label: $("u-pick").value, column: "true." + $("u-pick").value, scale: 1000, stroke: "#8040a0" }], 10, Ts, "mm or mrad", 1e-3));
    charts.push(new LiveChart($("chart-solve"), "controller solve time", [
      { label: "MPC QP [µs]", column: "ctrl.mpc.solve_us", stroke: "#c08020" }], 10, Ts, "µs", 10));
    charts.push(new LiveChart($("chart-force"), "tip force", [
      { label: "applied, tangential [N]", derive: tangentialForce, stroke: "#c04040" },
      { label: "estimated [N]", column: "ctrl.force.estimate", stroke: "#2060c0" },
      { label: "|applied| [N]", derive: forceMagnitude, stroke: "#bbbbbb" }], 10, Ts, "N", 0.1));
  }
  const qc = pickColumn(l, "q"), uc = pickColumn(l, $("u-pick").value);
  charts[0].setSeries(0, `q${sourceOf(qc)} [deg]`, qc);
  charts[2].setSeries(0, `${$("u-pick").value}${sourceOf(uc)}`, uc);
  charts.forEach((c) => c.setLayout(l));
  form?.setSensors(l.columns.filter((c) => c.startsWith("y.")).map((c) => c.slice(2)));
  charts[3].setTitle(charts[3].complete() ? "controller solve time (MPC QP)" : "solve time: none reported (LQR, PID)");
  charts[4].setTitle(charts[4].complete() ? "tip force: applied (tangential) and estimated"
    : "tip force applied (estimate: run the preset live_lshape_compliant)");
  showTorqueLimits();
  if (recording.active) stopRecording("a new run began");
  $("node").max = l.scene.nodes.length;
  if (l.scene.tip_node) $("node").value = l.scene.tip_node;
}

// The live force's component along the direction of increasing q at the node it acts
// on (axis × radius, the first joint's): what a force estimator about the motor axis sees.
function tangentialForce(l) {
  const c = (n) => l.columns.indexOf(n), ix = c("live.fx"), iy = c("live.fy"), iz = c("live.fz"), inode = c("live.node");
  const j = l.scene.joints[0];
  if (ix < 0 || inode < 0 || !j) return null;
  const a = new THREE.Vector3(...j.axis0), p0 = new THREE.Vector3(...j.point0), r = new THREE.Vector3(), t = new THREE.Vector3();
  return (tel, o) => {
    if (!tel[o + inode] || !view) return 0;
    const node = tel[o + inode] - 1;
    r.copy(view.rpos[node]).sub(p0);
    t.crossVectors(a, r.addScaledVector(a, -r.dot(a)));
    const len = t.length();
    return len > 1e-9 ? (t.x * tel[o + ix] + t.y * tel[o + iy] + t.z * tel[o + iz]) / len : 0;
  };
}
function forceMagnitude(l) {
  const [ix, iy, iz] = ["live.fx", "live.fy", "live.fz"].map((n) => l.columns.indexOf(n));
  return ix < 0 ? null : (tel, o) => Math.hypot(tel[o + ix], tel[o + iy], tel[o + iz]);
}

// Dashed lines at the rig's saturation (layout.torque_limit) and the controller's own limit.
function showTorqueLimits() {
  const lims = [];
  const rig = layout?.torque_limit?.[0];
  if (rig) lims.push(-rig, rig);
  const c = lastStatus?.controller?.torque_limit;
  if (typeof c === "number" && c > 0 && c !== rig) lims.push(-c, c);
  charts[1]?.setLimits(lims);
  charts[1]?.setTitle(lims.length ? `motor torque (limits ±${[...new Set(lims.filter((v) => v > 0))].join(", ±")} N·m, dashed)` : "motor torque");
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
}

function onFrame(f, l) {
  debug.frames++;
  debug.frame = f;
  debug.t = f.t;  // the session's simulated time [s]
  debug.rows += f.rows;
  debug.lost += f.lost;
  // The frame's state: what layout.state_source says it is (true, the controller's
  // estimate, or the measured state of a rig that measures every state).
  const x = l && f.stateSize === l.state_labels.length ? f.state : null;
  let source = l ? l.state_source : "none";
  if (x) debug.q = x[x.length - 1];  // q is the last state label
  if (x && l) debug.u25 = x[l.state_labels.indexOf("u25")];
  if (!l || !view) return;
  const iref = l.columns.indexOf("ref.0");
  if (f.rows && iref >= 0 && x) {
    const ref = f.telemetry[(f.rows - 1) * f.cols + iref];
    refOffset = ref - x[x.length - 1];
    showReference(ref);
  }
  // Node poses: the frame's (the server draws the true state, the controller's estimate,
  // or the measured state when the rig measures every state: docs/protocol.md §5).
  const poses = f.nodes ? f.poses : null, rigid = f.nodes ? f.rigidPoses : null;
  if (!poses && (f.rows || f.stateSize)) source = "none";  // rows but no state to draw
  if (source !== poseSource && (poses || source === "none")) {
    poseSource = debug.poseSource = source;
    $("pose-source").textContent = !hardware ? "" : source === "none" ? " · no state estimate: the 3D view is not updated"
      : ` · drawn from the ${source === "measured" ? "measured state" : "controller's estimate"}`;
  }
  const modal = poses && modes ? modes.poses(rigid, performance.now() / 1000) : null;
  if (modal) view.update(modal, rigid, 1);  // a mode: drawn about the rigid pose, true scale
  else if (poses) view.update(poses, rigid, view.exaggeration, refOffset);
  // Redraw when the picture changed: new rows, a mode, another exaggeration or reference.
  const look = `${f.t}|${view.exaggeration}|${refOffset}`;
  if (modal || look !== lastLook) dirty3d = true;
  lastLook = look;
  debug.q_frame = x ? x[x.length - 1] : null;
  debug.refOffset = refOffset;
  charts.forEach((c) => c.push(f));
  if (recording.active) {
    recording.push(f);
    $("record-state").textContent = `${recording.seconds().toFixed(1)} s`;
    if (!recording.active) stopRecording("window full");
  }
  $("clock").textContent = `t = ${f.t.toFixed(3)} s · ×${f.realTimeFactor.toFixed(2)} real time · ${frameState(f.flags)}`;
  if (f.rows) {
    const last = (f.rows - 1) * f.cols, cols = l.columns;
    const node = f.telemetry[last + cols.indexOf("live.node")];
    const fx = f.telemetry[last + cols.indexOf("live.fx")], fy = f.telemetry[last + cols.indexOf("live.fy")], fz = f.telemetry[last + cols.indexOf("live.fz")];
    view.showForce(node, fx, fy, fz);
    debug.liveForce = Math.hypot(fx, fy, fz);
    $("force-now").textContent = node ? `${Math.hypot(fx, fy, fz).toFixed(2)} N on node ${node}` : "no force";
  }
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
  form = new ControllerForm($("controller"), (c) => client.send(c));
  rig.refresh().catch((e) => debug.errors.push(`GET /api/rig: ${e.message}`));
  if (params.get("watch")) {
    attach(params.get("watch"), null);
  } else {
    const s = await createSession({ preset: params.get("preset") || "live_lshape" });
    own = { id: s.id, key: s.control_key };
    attach(s.id, s);
  }
  // The thesis experiments, each runnable live (GET /api/experiments).
  const presets = (debug.presets = await (await fetch("/api/experiments")).json());
  $("preset").append(...presets.filter((p) => !p.error).flatMap((p) =>
    p.runs.map((r) => new Option(`${p.name} · ${r}`, JSON.stringify([p.name, r])))));
  rig.setPresets(presets);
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
$("step").addEventListener("click", () => command("run-reply", { cmd: "step", count: 10 }));
$("speed").addEventListener("change", () => command("run-reply", { cmd: "speed", value: Number($("speed").value) }));
$("apply-spec").addEventListener("click", () => {
  let spec;
  try { spec = JSON.parse($("spec").value); } catch (e) { $("spec-reply").textContent = `not JSON: ${e.message}`; $("spec-reply").className = "reply error"; return; }
  command("spec-reply", { cmd: "set_controller", spec });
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
for (const [id, key, min, max, step] of PLANT) {
  attachSlider($(id), { min, max, step, onRelease: () => sendPlant(plantOverride(id, key)) });
}
function showPlant(o) {
  if (!o || plantEditing) return;
  for (const [id, key] of PLANT) $(id).value = String(key === "damping_scale" && o.zero_damping ? 0 : o[key]);
  $("gravity").checked = !o.zero_gravity;
  for (const [id] of PLANT) $(id).dispatchEvent(new Event("sync"));
}
$("apply-force").addEventListener("click", () => command("force-reply", { cmd: "apply_force", node: Number($("node").value),
  force: [Number($("fx").value), Number($("fy").value), Number($("fz").value)], duration: Number($("duration").value) }));
$("exaggeration").addEventListener("input", () => {
  $("exaggeration-value").textContent = `×${$("exaggeration").value}`;
  if (view) view.exaggeration = Number($("exaggeration").value);  // drawn with the next frame
});
$("load-modes").addEventListener("click", async () => {
  try {
    const list = await modes.load(layout.mechanism, debug.q ?? Math.PI / 2);
    $("mode").replaceChildren(new Option("none (live)", ""), ...list.map((m) =>
      new Option(`${m.index + 1}: ${m.oscillatory ? m.frequency_hz.toFixed(2) + " Hz" : "real, " + m.eigenvalue[0].toFixed(2) + " 1/s"}`, String(m.index))));
    $("mode-info").textContent = `${list.length} modes at q = ${((debug.q ?? Math.PI / 2) / DEG).toFixed(1)}°`;
  } catch (e) {
    $("mode-info").textContent = `modes: ${e.message}`;
  }
});
$("mode").addEventListener("change", () => {
  const v = $("mode").value;
  modes.select(v === "" ? null : Number(v));
  $("mode-info").textContent = modes.mode ? `mode ${Number(v) + 1}: ${modes.mode.frequency.toFixed(3)} Hz (animated at 1 Hz)` : "";
  debug.mode = modes.mode ? modes.mode.frequency : null;
});
$("freeze").addEventListener("click", () => {
  const on = !charts[0]?.frozen;
  charts.forEach((c) => c.freeze(on));
  $("freeze").textContent = on ? "scroll charts" : "freeze charts";
});
$("u-pick").addEventListener("change", () => {
  if (!layout) return;
  const u = $("u-pick").value, c = pickColumn(layout, u);
  charts[2].setSeries(0, `${u}${sourceOf(c)}`, c, layout);
});
function downloadCanvas(c, name) {
  const a = document.createElement("a");
  a.href = c.toDataURL("image/png");
  a.download = name;
  a.click();
}
$("png").addEventListener("click", () => downloadCanvas(canvas, "flexlab-view.png"));
// The charts (live ones, then the Bode plots if loaded) stacked into one image, each under its title.
$("png-charts").addEventListener("click", () => {
  const parts = [...charts.map((c) => [c.plot.root.querySelector(".u-title")?.textContent ?? "", c.plot.ctx.canvas]),
    ...analysis.canvases().map((cv, i) => [i ? "Bode phase" : "Bode magnitude", cv])];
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
  downloadCanvas(out, "flexlab-charts.png");
});
function stopRecording(why) {
  recording.stop();
  $("record").textContent = "record";
  $("record-state").textContent = `${recording.seconds().toFixed(2)} s recorded (${recording.rows} samples)` +
    (recording.meta.lost ? `, ${recording.meta.lost} lost to lag` : "") + (why ? `, ${why}` : "");
  $("record-csv").disabled = $("record-json").disabled = recording.rows === 0;
}
$("record").addEventListener("click", () => {
  if (recording.active) return stopRecording("");
  if (!layout) return;
  recording.start(layout, Number($("record-window").value), { session: sessionId, mechanism: layout.mechanism, started: new Date().toISOString() });
  if (recording.shortened) $("record-state").textContent = `window shortened to ${(recording.maxRows * layout.Ts).toFixed(1)} s (memory)`;
  $("record").textContent = "stop";
  $("record-csv").disabled = $("record-json").disabled = true;
});
function exportRecording(ext, make) {
  try {
    download(`flexlab-${sessionId}-recording.${ext}`, make());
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
    debug.bode = { points: j.omega_rad_s.length, poles: j.poles.length, shown: analysis.drawPoles(Number($("pole-radius").value)) };
    $("bode-info").textContent = `at q = ${(q / DEG).toFixed(1)}°: ${j.poles.length} poles; input ${j.input}`;
  } catch (e) {
    $("bode-info").textContent = `Bode: ${e.message}`;
  }
});
$("pole-radius").addEventListener("change", () => { if (debug.bode) debug.bode.shown = analysis.drawPoles(Number($("pole-radius").value)); });
$("csv").addEventListener("click", async () => {
  const res = await fetch(`/api/sessions/${encodeURIComponent(sessionId)}/telemetry?format=csv`);
  if (!res.ok) {
    const e = await res.json().catch(() => ({}));
    $("record-state").textContent = `CSV: ${res.status} ${e.detail ?? e.error ?? ""}`;
    return;
  }
  const a = document.createElement("a");
  a.href = URL.createObjectURL(await res.blob());
  a.download = `flexlab-${sessionId}.csv`;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
});

// Drag a node: a spring pull towards the mouse (MuJoCo-style), released on mouse up.
const ray = new THREE.Raycaster(), mouse = new THREE.Vector2(), plane = new THREE.Plane(), hit = new THREE.Vector3();
let drag = null, turning = null, lastSent = 0;
function toMouse(ev) {
  const r = canvas.getBoundingClientRect();
  mouse.set(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
  ray.setFromCamera(mouse, camera);
}
canvas.addEventListener("pointerdown", (ev) => {
  toMouse(ev);
  const hits = view ? ray.intersectObjects(view.bars.map((b) => b.mesh)) : [];
  if (hits.length && control && !hardware) {
    let best = 0, bestD = Infinity;
    for (let i = 0; i < view.nodes; i++) {
      const dd = view.nodePosition(i).distanceTo(hits[0].point);
      if (dd < bestD && !layout.scene.nodes[i].fixed) { best = i; bestD = dd; }
    }
    // The spring pulls the node's true position; the drawing is exaggerated, so the
    // target is the true position moved as the mouse moves from the drawn node.
    drag = { node: best + 1, offset: view.nodePosition(best).clone().sub(view.truePosition(best)) };
    plane.setFromNormalAndCoplanarPoint(camera.getWorldDirection(new THREE.Vector3()), view.nodePosition(best));
  } else {
    turning = { x: ev.clientX, y: ev.clientY, az: orbit.az, el: orbit.el };
  }
  canvas.setPointerCapture(ev.pointerId);
});
canvas.addEventListener("pointermove", (ev) => {
  if (turning) {
    orbit.az = turning.az - (ev.clientX - turning.x) * 0.01;
    orbit.el = Math.max(-1.4, Math.min(1.4, turning.el + (ev.clientY - turning.y) * 0.01));
    placeCamera();
  } else if (drag && performance.now() - lastSent > 50) {
    toMouse(ev);
    if (ray.ray.intersectPlane(plane, hit)) {
      hit.sub(drag.offset);
      lastSent = performance.now();
      client.send({ cmd: "spring_pull", node: drag.node, target: [hit.x, hit.y, hit.z], stiffness: Number($("stiffness").value), damping: 2 })
        .catch((e) => { $("force-reply").textContent = `${e.field}: ${e.detail}`; });
    }
  }
});
canvas.addEventListener("pointerup", () => {
  if (drag) client.send({ cmd: "release" }).catch(() => {});
  drag = null;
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
  charts.forEach((c) => c.draw());
  if (dirty3d) {
    renderer.render(scene3, camera);
    dirty3d = false;
    if (lastDraw3d) drawTimes.push(now - lastDraw3d);
    if (drawTimes.length > 600) drawTimes.shift();
    lastDraw3d = now;
  }
  debug.renderMs = performance.now() - t0;
  debug.chartPoints = charts.length ? charts[0].n : 0;
  requestAnimationFrame(render);
}
/** Where node n (1-based) is on the canvas, in page pixels (for tests and tools). */
debug.nodeOnScreen = (n) => {
  const p = view.nodePosition(n - 1).clone().project(camera), r = canvas.getBoundingClientRect();
  return { x: r.left + ((p.x + 1) / 2) * r.width, y: r.top + ((1 - p.y) / 2) * r.height };
};
/** Node n (1-based) of the rigid (ERLS) pose and of the reference ghost, [x, y, z] m. */
debug.rigidNode = (n) => view.rpos[n - 1].toArray();
debug.referenceNode = (n) => view.referencePosition(n - 1).toArray();
/** Closes the session's WebSocket (it reconnects by itself): what the page does while it is down. */
debug.dropConnection = () => client.ws.close();
/** The chart buffers of the q chart: t, q [deg], reference [deg]. */
debug.qSeries = () => charts[0].views().map((a) => Array.from(a));

window.addEventListener("error", (e) => debug.errors.push(String(e.message)));
resize();
placeCamera();
requestAnimationFrame(render);
start().catch((e) => { setConnection("failed", e.message); debug.errors.push(e.message); });
