// The dashboard: one live session per tab (or ?watch=<id> to watch someone's),
// its mechanism in 3D, live charts, and the controls that send the protocol's
// commands (docs/protocol.md), each answered next to its control. ?token=<token>
// (the URL `flexlab serve` prints) is the server's access token, passed on to
// every REST call and WebSocket. On a server with a rig, the rig panel moves the
// page to a hardware session; there the controls the server refuses are disabled.
// The layout's "system" picks the view: the flexible mechanism (BeamView of
// layout.scene) or the planar cable robot (CableView of layout.cable, thesis ch. 7),
// each with its own charts and controls; ?preset=<name> starts the page's session
// on that experiment (e.g. live_feriba3).
import * as THREE from "/node_modules/three/build/three.module.js";
import { BeamView } from "./beam_view.js";
import { CABLE_COLOURS, CableView, PLANE_Y, tensionGradient, toRobot } from "./cable_view.js";
import { LiveChart } from "./charts.js";
import { ControllerForm } from "./controller_form.js";
import { ModeAnimator } from "./modes.js";
import { SessionClient, createSession, deleteSession, frameState, progressText, robotWorkspace, sessionStatus, setAccessToken } from "./protocol.js";
import { RigPanel, timingText } from "./rig_panel.js";
import { fillPresetMenu } from "./preset_menu.js";
import { Analysis } from "./analysis.js";
import { RobustPanel } from "./robust.js";
import { Recording, download, metadataLines } from "./recording.js";
import { attachSlider } from "./slider.js";
import { StepTable } from "./step_table.js";
import { setUpOrientation } from "./orientation.js";
import { LoopPanel } from "./loop_panel.js";
import { Baseline } from "./baseline.js";
import { LabPanel } from "./lab_panel.js";
import { LapTable } from "./lap_table.js";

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
let view = null;        // the mechanism's BeamView (made with the first mechanism layout)
let cableView = null;   // the cable robot's CableView (made with a cable layout)
let cableKey = "";      // the layout.cable it was made of (JSON)

// Orbit camera: drag on empty space turns, wheel zooms, about the mechanism's centre;
// for the cable robot it looks down on the robot's (horizontal) plane.
const ORBITS = {
  mechanism: { az: 0.6, el: 0.35, r: 1.6, target: [0, 0.25, 0.25] },
  cable_robot: { az: 0, el: 1.3, r: 1.05, target: [0, PLANE_Y, 0.03] },
};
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
const HISTORY_S = 60;  // [s] kept by every live chart (its span select shows the last 10, 30 or 60)
const charts = (debug.charts = []);            // the mechanism's charts
const cableCharts = (debug.cableCharts = []);  // the cable robot's charts
let system = "";  // what the page shows: "mechanism" or "cable_robot" (layout.system)
const systemOf = (l) => l.system ?? "mechanism";
const activeCharts = () => (system === "cable_robot" ? cableCharts : charts);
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
  showDragHint();
}
function showDragHint() {
  const what = system === "cable_robot" ? "the disc" : "a node";
  canvas.title = hardware ? `turn: drag; pulling ${what}: ${NOT_ON_RIG}` : "";
  $("drag-hint").textContent = hardware ? `pulling ${what}: ${NOT_ON_RIG}`
    : system === "cable_robot" ? `drag the disc to pull it (at most ${CABLE_PULL_MAX} N)` : `drag ${what} to pull it (at most ${TIP_PULL_MAX} N)`;
}

// The page shows one system: the other's controls, charts and view are hidden
// (the cable robot has no scene, modes, Bode analysis or plant overrides: the
// note #cable-note says why), and the camera moves to the system's default.
let stiffnessEdited = false;
$("stiffness").addEventListener("input", () => { stiffnessEdited = true; });
function setSystem(sys) {
  if (sys === system) return;
  system = debug.system = sys;
  const cable = sys === "cable_robot";
  for (const el of document.querySelectorAll(".lshape-only")) el.hidden = cable;
  for (const el of document.querySelectorAll(".cable-only")) el.hidden = !cable;
  if (view) view.group.visible = !cable;
  if (cableView) cableView.group.visible = cable;
  const o = ORBITS[sys] ?? ORBITS.mechanism;
  Object.assign(orbit, { az: o.az, el: o.el, r: o.r });
  orbit.target.set(...o.target);
  placeCamera();
  // A spring on a 0.1 kg disc held by 0.5…3.5 N cables: softer than on the arm's tip.
  if (!stiffnessEdited) $("stiffness").value = cable ? "20" : "200";
  if ([...charts, ...cableCharts].some((c) => c.frozen)) {
    [...charts, ...cableCharts].forEach((c) => c.freeze(false));
    $("freeze").textContent = "freeze charts";
  }
  form?.setSystem(sys);
  document.title = cable ? "FlexLab — live cable robot" : "FlexLab — live L-shape";
  showDragHint();
  dirty3d = true;
}

function onLayout(l) {
  layout = debug.layout = l;
  if (Boolean(l.rig) !== hardware) setHardware(Boolean(l.rig));
  rig.setSession(sessionId, hardware);
  setSystem(systemOf(l));  // first: the system's chart containers must be shown before charts are made in them
  if (system === "cable_robot") onCableLayout(l);
  else onMechanismLayout(l);
  form?.setSensors(l.columns.filter((c) => c.startsWith("y.")).map((c) => c.slice(2)));
  showTorqueLimits();
  if (recording.active) stopRecording("a new run began");
}

function onMechanismLayout(l) {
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
      { label: "reference [deg]", column: "ref.0", scale: 1 / DEG, stroke: "#c04040" },
      { label: "compliant reference [deg]", derive: compliantReference, scale: 1 / DEG, stroke: "#e09020" }], HISTORY_S, Ts, "deg", 0.01));
    charts.push(new LiveChart($("chart-tau"), "motor torque", [
      { label: "τ [N·m]", column: "tau.0", stroke: "#208040" },
      { label: "command [N·m]", column: "cmd.0", stroke: "#a0a0a0" }], HISTORY_S, Ts, "N·m", 0.01));
    charts.push(new LiveChart($("chart-u"), "elastic DOF", [
      { label: $("u-pick").value, column: "true." + $("u-pick").value, scale: 1000, stroke: "#8040a0" }], HISTORY_S, Ts, "mm or mrad", 1e-3));
    charts.push(new LiveChart($("chart-solve"), "controller solve time", [
      { label: "MPC QP [µs]", column: "ctrl.mpc.solve_us", stroke: "#c08020" }], HISTORY_S, Ts, "µs", 10));
    charts.push(new LiveChart($("chart-force"), "tip force", [
      { label: "applied, tangential [N]", derive: tangentialForce, stroke: "#c04040" },
      { label: "estimated [N]", column: "ctrl.force.estimate", stroke: "#2060c0" },
      { label: "|applied| [N]", derive: forceMagnitude, stroke: "#bbbbbb" }], HISTORY_S, Ts, "N", 0.1));
  }
  charts.forEach((c) => c.setSpan(Number($("chart-span").value)));
  const qc = pickColumn(l, "q"), uc = pickColumn(l, $("u-pick").value);
  charts[0].setSeries(0, `q${sourceOf(qc)} [deg]`, qc);
  charts[2].setSeries(0, `${$("u-pick").value}${sourceOf(uc)}`, uc);
  charts.forEach((c) => c.setLayout(l));
  charts[4].setTitle(charts[4].complete() ? "tip force: applied (tangential) and estimated"
    : "tip force applied (estimate: run the preset live_lshape_compliant)");
  $("node").max = l.scene.nodes.length;
  if (l.scene.tip_node) $("node").value = l.scene.tip_node;
}

// ---- the cable robot (layout.system "cable_robot", layout.cable) ----
let cc = null;  // the cable layout's column indices
const CABLE_POSE = ["x", "y", "theta"];
// A pose column: the true state (a simulated rig), else the controller's estimate.
const poseColumn = (l, k) => [`true.${CABLE_POSE[k]}`, `ctrl.p_hat.${CABLE_POSE[k]}`].find((c) => l.columns.includes(c)) ?? `true.${CABLE_POSE[k]}`;
// A tracking error e = pose − reference (ref.0 … ref.2 = x, y, θ), ×1000 on the chart: mm, mrad.
const trackingError = (k) => (l) => {
  const ip = l.columns.indexOf(poseColumn(l, k)), ir = l.columns.indexOf(`ref.${k}`);
  return ip < 0 || ir < 0 ? null : (tel, o) => tel[o + ip] - tel[o + ir];
};

function onCableLayout(l) {
  const c = l.cable, key = JSON.stringify(c);
  if (!cableView || key !== cableKey) {
    cableView?.dispose();
    cableView = new CableView(scene3, c);
    cableKey = key;
    showTensionScale(c);
  }
  cableView.clearTrace();
  traceT = -Infinity;
  const m = c.pulleys.length, idx = (n) => l.columns.indexOf(n);
  cc = {
    pose: [0, 1, 2].map((k) => idx(poseColumn(l, k))), ref: [0, 1, 2].map((k) => idx(`ref.${k}`)),
    T: Array.from({ length: m }, (_, i) => idx(`ctrl.T${i + 1}`)), feasible: idx("ctrl.feasible"), margin: idx("ctrl.margin"),
    node: idx("live.node"), fx: idx("live.fx"), fy: idx("live.fy"), t: idx("t"),
    poseSource: poseColumn(l, 0).startsWith("ctrl.") ? "estimate" : "true",
  };
  if (!cableCharts.length) {
    const Ts = l.Ts;
    cableCharts.push(new LiveChart($("chart-cable-error"), "tracking error (pose − reference)", [
      { label: "x [mm]", derive: trackingError(0), scale: 1000, stroke: "#2060c0" },
      { label: "y [mm]", derive: trackingError(1), scale: 1000, stroke: "#c04040" },
      { label: "θ [mrad]", derive: trackingError(2), scale: 1000, stroke: "#208040" }], HISTORY_S, Ts, "mm, mrad", 1e-3));
    cableCharts.push(new LiveChart($("chart-cable-tension"), "cable tensions", Array.from({ length: m }, (_, i) => (
      { label: `T${i + 1} [N]`, column: `ctrl.T${i + 1}`, stroke: CABLE_COLOURS[i % CABLE_COLOURS.length] })), HISTORY_S, Ts, "N", 0.01));
    cableCharts.push(new LiveChart($("chart-cable-tau"), "motor torques", Array.from({ length: m }, (_, i) => (
      { label: `τ${i + 1} [N·m]`, column: `tau.${i}`, stroke: CABLE_COLOURS[i % CABLE_COLOURS.length] })), HISTORY_S, Ts, "N·m", 1e-4));
  }
  cableCharts.forEach((ch) => { ch.setLayout(l); ch.setSpan(Number($("chart-span").value)); });
  cableCharts[1].setLimits([c.tension_min, c.tension_max]);
  cableCharts[1].setTitle(`commanded cable tensions (limits ${c.tension_min} and ${c.tension_max} N, dashed)`);
  cableCharts[0].setTitle(cableCharts[0].complete() ? `tracking error (${poseColumn(l, 0).startsWith("true.") ? "true" : "estimated"} pose − reference)`
    : "tracking error: no reference pose in this run");
}

// The tension scale's legend: the gradient and its ends, T_min and T_max [N].
function showTensionScale(c) {
  $("tension-bar").style.background = tensionGradient();
  $("tension-min").textContent = `T_min ${c.tension_min} N`;
  $("tension-max").textContent = `T_max ${c.tension_max} N`;
  $("tension-values").replaceChildren(...c.pulleys.map((_, i) => {
    const s = Object.assign(document.createElement("span"), { className: "tension" });
    s.append(Object.assign(document.createElement("b"), { textContent: `${i + 1}` }), document.createElement("i"), document.createElement("em"));
    s.firstChild.style.color = CABLE_COLOURS[i % CABLE_COLOURS.length];
    return s;
  }));
}
function showTensions(v) {
  const spans = $("tension-values").children;
  for (let i = 0; i < spans.length; i++) {
    const T = v.tensions[i];
    spans[i].children[1].style.background = v.colours[i];
    spans[i].children[2].textContent = Number.isFinite(T) ? `${T.toFixed(2)} N` : "—";
    spans[i].classList.toggle("at-limit", v.atLimit[i] === "max");
    spans[i].classList.toggle("at-min", v.atLimit[i] === "min");
  }
  const which = (kind) => v.atLimit.map((a, i) => (a === kind ? i + 1 : 0)).filter(Boolean);
  const high = which("max"), low = which("min");
  const margin = Number.isFinite(v.margin) ? `margin ${(Math.abs(v.margin) < 5e-3 ? 0 : v.margin).toFixed(2)} N` : "";
  $("tension-state").textContent = !v.feasible ? `INFEASIBLE wrench (margin ${v.margin.toFixed(2)} N): the tensions of least violation`
    : [high.length ? `cable ${high.join(", ")} at T_max or beyond` : "", low.length ? `cable ${low.join(", ")} at T_min` : "", margin]
      .filter(Boolean).join(" · ");
  $("tension-state").className = !v.feasible || high.length ? "error" : "";
}

let traceT = -Infinity;  // t [s] of the trace's last point
const TRACE_DT = 0.005;
function onCableFrame(f, l, x) {
  if (!cableView || !cc) return;
  const tel = f.telemetry, C = f.cols;
  // The trace: a point per 5 ms of the rows' pose.
  if (cc.pose[0] >= 0) {
    for (let r = 0; r < f.rows; r++) {
      const o = r * C, t = tel[o + cc.t];
      if (t < traceT) traceT = -Infinity;  // a new run's rows
      if (t - traceT >= TRACE_DT - 1e-9) {
        cableView.pushTrace(tel[o + cc.pose[0]], tel[o + cc.pose[1]]);
        traceT = t;
      }
    }
  }
  const v = (debug.cable ??= { drawn: 0 });
  if (f.rows) {
    const o = (f.rows - 1) * C, at = (i) => (i >= 0 ? tel[o + i] : NaN);
    v.tensions = cc.T.map(at);
    v.feasible = cc.feasible < 0 || at(cc.feasible) !== 0;
    v.margin = at(cc.margin);
    v.ref = cc.ref.map(at);
    v.row = { t: at(cc.t), pose: cc.pose.map(at), ref: v.ref };
    const fx = at(cc.fx), fy = at(cc.fy);
    v.liveForce = Number.isFinite(fx) ? Math.hypot(fx, fy) : 0;
    v.force = [fx, fy];
    debug.liveForce = v.liveForce;
    cableView.showForce(fx, fy);
    $("force-now").textContent = at(cc.node) ? `${v.liveForce.toFixed(2)} N on the disc` : "no force";
  }
  // The disc: the frame's state (x, y, θ first), else the newest row's pose (on a rig, the
  // controller's estimate ctrl.p_hat.*).
  const pose = x ? [x[0], x[1], x[2]] : v.row?.pose;
  const source = x ? l.state_source : cc.poseSource;
  if (source !== poseSource) {
    poseSource = debug.poseSource = source;
    $("pose-source").textContent = !hardware || source === "true" ? "" : source === "estimate" ? " · drawn from the controller's estimate"
      : source === "measured" ? " · drawn from the measured state" : "";
  }
  if (!pose || !pose.every(Number.isFinite)) return;
  const look = `${f.t}|${pose.join()}|${v.tensions?.join()}`;
  if (look === lastLook) return;
  lastLook = look;
  cableView.update(pose[0], pose[1], pose[2], v.tensions ?? null, v.feasible ?? true, v.ref ?? null);
  dirty3d = true;
  if (drag?.cable && performance.now() - lastSent > 50) sendCablePull();  // the disc moved: the target with it
  Object.assign(v, {
    drawn: cableView.drawn, disc: [...cableView.pose], colours: [...cableView.colours], atLimit: [...cableView.atLimit],
    cables: cableView.cables.filter((m) => m.visible).length, trace: cableView.traceCount,
    rimPoints: cableView.rimPoints.map((p) => [...p]), pulleyPoints: cableView.pulleyPoints.map((p) => [...p]),
  });
  showTensions({ tensions: cableView.tensions, colours: cableView.colours, atLimit: cableView.atLimit, feasible: cableView.feasible, margin: v.margin ?? NaN });
}

// The compliant controller's shifted reference, ref.0 + ctrl.hybrid.delta (control/hybrid_force.h;
// a live session reserves the column, NaN under any other law: then nothing is drawn).
function compliantReference(l) {
  const ir = l.columns.indexOf("ref.0"), id = l.columns.indexOf("ctrl.hybrid.delta");
  return ir < 0 || id < 0 ? null : (tel, o) => tel[o + ir] + tel[o + id];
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
  const [chart, title] = system === "cable_robot" ? [cableCharts[2], "motor torques"] : [charts[1], "motor torque"];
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
  showSolveTitle(s.controller?.type);
  showEnvelope(s.envelope);
  if (system === "mechanism" && charts[0]) {
    stepTable ??= (debug.stepTable = new StepTable($("steps-table"), $("steps-note"), (debug.baseline = new Baseline(charts[0]))));
    stepTable.show(s);
    freezeAfterStep(s.steps);
    labPanel.show(s.lab);
    loopPanel.controllerChanged(s.controller, sessionId);
  } else if (system === "cable_robot") {
    lapTable.show(s);
    labPanel.show(s.lab);
  }
}
// status.envelope (server/state_envelope.h): the arm far from its reference for seconds, or
// the structure bent beyond what it survives. The simulation goes on; the banner offers a reset.
function showEnvelope(e) {
  $("envelope").hidden = !e;
  if (e) $("envelope-what").textContent = `${e.what} (since t = ${e.t.toFixed(2)} s). The controller does not hold the arm: ` +
    (lastStatus?.preset ? `restart ${lastStatus.preset} (its own controller), then try other gains.` : "reset, then try other gains.");
  $("envelope-reset").textContent = lastStatus?.preset ? "restart the preset" : "reset the run";
}
// Only the MPC reports a solve time (ctrl.mpc.solve_us: a live session reserves the
// column, NaN under any other controller; docs/protocol.md): the title says which runs.
function showSolveTitle(type) {
  if (system !== "mechanism" || !charts[3]) return;
  const title = type === "mpc" && charts[3].complete() ? "controller solve time (MPC QP)"
    : `solve time: none reported (${type ?? "this controller"}: only the MPC reports one)`;
  charts[3].setTitle(title);  // (a no-op when unchanged)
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
  if (l && systemOf(l) !== system) return;  // the last frames of a run of the other system
  if (l && system === "cable_robot") {
    onCableFrame(f, l, x);
    return frameTail(f, l);
  }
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
  else if (poses) view.update(poses, rigid, view.exaggeration, refOffset, $("exaggerate-sag").checked ? rigid : f.equilibriumPoses);
  // Redraw when the picture changed: new rows, a mode, another exaggeration or reference.
  const look = `${f.t}|${view.exaggeration}|${refOffset}|${$("exaggerate-sag").checked}`;
  if (modal || look !== lastLook) dirty3d = true;
  lastLook = look;
  debug.q_frame = x ? x[x.length - 1] : null;
  debug.refOffset = refOffset;
  frameTail(f, l);
  if (f.rows) {
    const last = (f.rows - 1) * f.cols, cols = l.columns;
    const node = f.telemetry[last + cols.indexOf("live.node")];
    const fx = f.telemetry[last + cols.indexOf("live.fx")], fy = f.telemetry[last + cols.indexOf("live.fy")], fz = f.telemetry[last + cols.indexOf("live.fz")];
    view.showForce(node, fx, fy, fz);
    debug.liveForce = Math.hypot(fx, fy, fz);
    if (Number.isFinite(debug.liveForce)) debug.maxLiveForce = Math.max(debug.maxLiveForce ?? 0, debug.liveForce);
    $("force-now").textContent = node ? `${Math.hypot(fx, fy, fz).toFixed(2)} N on node ${node}` : "no force";
  }
}

// What every frame does, whichever the system: charts, the recording, the clock.
function frameTail(f) {
  activeCharts().forEach((c) => c.push(f));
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
let stepTable = null;  // made with the joint-angle chart (its baseline draws there)
const lapTable = (debug.lapTable = new LapTable($("laps-table"), $("laps-note")));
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
for (const [id, key, min, max, step] of PLANT) {
  attachSlider($(id), { min, max, step, onRelease: () => sendPlant(plantOverride(id, key)) });
}
function showPlant(o) {
  if (!o || plantEditing) return;
  for (const [id, key] of PLANT) $(id).value = String(key === "damping_scale" && o.zero_damping ? 0 : o[key]);
  $("gravity").checked = !o.zero_gravity;
  for (const [id] of PLANT) $(id).dispatchEvent(new Event("sync"));
}
// A force pulse: on a node of the mechanism, or on the cable robot's disc (node 1) in its plane.
$("apply-force").addEventListener("click", () => {
  const cable = system === "cable_robot";
  command("force-reply", { cmd: "apply_force", node: cable ? 1 : Number($("node").value),
    force: [Number($("fx").value), Number($("fy").value), cable ? 0 : Number($("fz").value)], duration: Number($("duration").value) });
});
// The cable robot's wrench-feasible workspace for a wrench box, at the disc's θ now
// (GET /api/robots/{name}/workspace), drawn on the table until hidden or the run changes.
$("ws-show").addEventListener("click", () => {
  if (!cableView || system !== "cable_robot") return;
  const theta = cableView.pose[2] * 180 / Math.PI, f = Number($("ws-force").value), m = Number($("ws-moment").value);
  let text = "";
  const shown = robotWorkspace(layout.mechanism, theta.toFixed(3), [f, f, m]).then((map) => {
    cableView.showWorkspace(map);
    debug.workspace = { cells: map.feasible_cells, of: map.x.length * map.y.length, theta, wrench: map.wrench };
    text = `✓ feasible in ${map.feasible_cells} of ${map.x.length * map.y.length} cells (green)`;
    dirty3d = true;
  });
  reply($("ws-reply"), shown).then((ok) => { if (ok) $("ws-reply").textContent = text; });
});
$("ws-hide").addEventListener("click", () => { cableView?.showWorkspace(null); debug.workspace = null; dirty3d = true; });
$("exaggeration").addEventListener("input", () => {
  $("exaggeration-value").textContent = `×${$("exaggeration").value}`;
  if (view) view.exaggeration = Number($("exaggeration").value);  // drawn with the next frame
});
$("exaggerate-sag").addEventListener("change", () => {
  $("exaggeration-base").textContent = $("exaggerate-sag").checked ? "about the undeformed pose" : "about the static sag";
});
$("load-modes").addEventListener("click", async () => {
  if (!modes) return;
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
  if (!modes) return;
  modes.select(v === "" ? null : Number(v));
  $("mode-info").textContent = modes.mode ? `mode ${Number(v) + 1}: ${modes.mode.frequency.toFixed(3)} Hz (animated at 1 Hz)` : "";
  debug.mode = modes.mode ? modes.mode.frequency : null;
});
function freezeCharts(on) {
  activeCharts().forEach((c) => c.freeze(on));
  $("freeze").textContent = on ? "scroll charts" : "freeze charts";
}
$("freeze").addEventListener("click", () => freezeCharts(!activeCharts()[0]?.frozen));
$("chart-span").addEventListener("change", () => [...charts, ...cableCharts].forEach((c) => c.setSpan(Number($("chart-span").value))));
// "freeze after a step": when a new step report arrives (its record complete), the charts
// stop on it; "scroll charts" goes on.
let lastStepSeen = null;
function freezeAfterStep(steps) {
  const newest = steps?.length ? steps[steps.length - 1].index : 0;
  if (lastStepSeen !== null && newest > lastStepSeen && $("auto-freeze").checked && !activeCharts()[0]?.frozen) {
    freezeCharts(true);
    debug.autoFrozen = newest;
  }
  lastStepSeen = newest;
}
$("u-pick").addEventListener("change", () => {
  if (!layout || system !== "mechanism" || !charts.length) return;
  const u = $("u-pick").value, c = pickColumn(layout, u);
  charts[2].setSeries(0, `${u}${sourceOf(c)}`, c, layout);
});
function downloadCanvas(c, name) {
  const a = document.createElement("a");
  a.href = c.toDataURL("image/png");
  a.download = name;
  a.click();
}
$("png").addEventListener("click", () => downloadCanvas(canvas, `${exportName()}-view.png`));
// The camera back to the system's default.
$("reset-view").addEventListener("click", () => {
  const o = ORBITS[system] ?? ORBITS.mechanism;
  Object.assign(orbit, { az: o.az, el: o.el, r: o.r });
  orbit.target.set(...o.target);
  placeCamera();
});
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
  const parts = [...activeCharts().map((c) => [c.plot.root.querySelector(".u-title")?.textContent ?? "", c.plot.ctx.canvas]),
    ...(system === "cable_robot" ? [] : analysis.canvases()).map((cv, i) => [i ? "Bode phase" : "Bode magnitude", cv]),
    ...(system === "cable_robot" ? [] : robust.canvases())];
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

// Drag a node: a spring pull towards the mouse (MuJoCo-style), released on mouse up.
const ray = new THREE.Raycaster(), mouse = new THREE.Vector2(), plane = new THREE.Plane(), hit = new THREE.Vector3();
let drag = null, turning = null, lastSent = 0;
function toMouse(ev) {
  const r = canvas.getBoundingClientRect();
  mouse.set(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
  ray.setFromCamera(mouse, camera);
}
// The cable robot: grab the disc; the spring's target moves on the robot's plane and is
// sent in the robot's coordinates (x, y, 0) [m], node 1 = the disc centre. Its cables
// pull 3.5 N at most, and a pull they cannot hold spins the disc until the run faults:
// the target is kept within CABLE_PULL_MAX / k of the disc, sent again as the disc moves.
const CABLE_PULL_MAX = 2;  // [N]
// The arm's: 10 N on the tip bends it ~3 mm (a 2 N pulse moves u25 0.5 mm); 38 N was reachable.
const TIP_PULL_MAX = 10;  // [N]
function sendCablePull() {
  if (!drag?.cable || !drag.wanted || !cableView) return;
  const k = Number($("stiffness").value), [px, py] = cableView.pose;
  let dx = drag.wanted[0] - px, dy = drag.wanted[1] - py;
  const d = Math.hypot(dx, dy), reach = k > 0 ? CABLE_PULL_MAX / k : Infinity;
  if (d > reach) { dx *= reach / d; dy *= reach / d; }
  const target = (debug.springTarget = [px + dx, py + dy]);
  lastSent = performance.now();
  cableView.showSpring(target);
  dirty3d = true;
  client.send({ cmd: "spring_pull", node: 1, target: [target[0], target[1], 0], stiffness: k, damping: 2 })
    .catch((e) => { $("force-reply").textContent = e.field ? `${e.field}: ${e.detail}` : e.detail; });
}
const robotPlane = new THREE.Plane(new THREE.Vector3(0, 1, 0), -PLANE_Y);
canvas.addEventListener("pointerdown", (ev) => {
  toMouse(ev);
  if (system === "cable_robot") {
    const grabbed = cableView && control && !hardware && ray.intersectObjects(cableView.pickables()).length &&
      ray.ray.intersectPlane(robotPlane, hit);
    if (grabbed) {
      const [hx, hy] = toRobot(hit), [dx, dy] = cableView.pose;
      drag = { node: 1, cable: true, offset: [hx - dx, hy - dy] };
    } else {
      turning = { x: ev.clientX, y: ev.clientY, az: orbit.az, el: orbit.el };
    }
    canvas.setPointerCapture(ev.pointerId);
    return;
  }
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
  } else if (drag?.cable) {
    toMouse(ev);
    if (ray.ray.intersectPlane(robotPlane, hit)) {
      const [hx, hy] = toRobot(hit);
      drag.wanted = debug.springWanted = [hx - drag.offset[0], hy - drag.offset[1]];
      if (performance.now() - lastSent > 50) sendCablePull();
    }
  } else if (drag && performance.now() - lastSent > 50) {
    toMouse(ev);
    if (ray.ray.intersectPlane(plane, hit)) {
      hit.sub(drag.offset);
      // At most TIP_PULL_MAX: the target within TIP_PULL_MAX / k of the node's true position.
      const node = view.truePosition(drag.node - 1), k = Number($("stiffness").value);
      const reach = TIP_PULL_MAX / Math.max(k, 1e-9), d = hit.distanceTo(node);
      if (d > reach) hit.sub(node).multiplyScalar(reach / d).add(node);
      debug.springTarget = [hit.x, hit.y, hit.z];
      lastSent = performance.now();
      client.send({ cmd: "spring_pull", node: drag.node, target: [hit.x, hit.y, hit.z], stiffness: Number($("stiffness").value), damping: 2 })
        .catch((e) => { $("force-reply").textContent = `${e.field}: ${e.detail}`; });
    }
  }
});
canvas.addEventListener("pointerup", () => {
  if (drag) client.send({ cmd: "release" }).catch(() => {});
  if (drag?.cable) {
    cableView?.showSpring(null);
    debug.springTarget = debug.springWanted = null;
    dirty3d = true;
  }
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
  if (system === "mechanism") debug.baseline?.update();
  activeCharts().forEach((c) => c.draw());
  if (dirty3d) {
    renderer.render(scene3, camera);
    dirty3d = false;
    if (lastDraw3d) drawTimes.push(now - lastDraw3d);
    if (drawTimes.length > 600) drawTimes.shift();
    lastDraw3d = now;
  }
  debug.renderMs = performance.now() - t0;
  debug.chartPoints = activeCharts().length ? activeCharts()[0].n : 0;
  requestAnimationFrame(render);
}
/** Where node n (1-based) is on the canvas, in page pixels (for tests and tools). */
debug.nodeOnScreen = (n) => {
  const p = view.nodePosition(n - 1).clone().project(camera), r = canvas.getBoundingClientRect();
  return { x: r.left + ((p.x + 1) / 2) * r.width, y: r.top + ((1 - p.y) / 2) * r.height };
};
/** Node n (1-based) as drawn (exaggerated), [x, y, z] m. */
debug.drawnNode = (n) => view.nodePosition(n - 1).toArray();
/** Node n (1-based) of the rigid (ERLS) pose and of the reference ghost, [x, y, z] m. */
debug.rigidNode = (n) => view.rpos[n - 1].toArray();
debug.referenceNode = (n) => view.referencePosition(n - 1).toArray();
/** Where the cable robot is drawn on the canvas, in page pixels: the disc centre, each cable's midpoint, the reference point. */
debug.cableOnScreen = () => {
  const r = canvas.getBoundingClientRect();
  const screen = (v) => {
    const p = v.project(camera);
    return { x: r.left + ((p.x + 1) / 2) * r.width, y: r.top + ((1 - p.y) / 2) * r.height };
  };
  return { disc: screen(cableView.discWorld()), cables: cableView.cables.map((_, i) => screen(cableView.cableMidWorld(i))),
    ref: screen(cableView.ref.position.clone()) };
};
/** The cable charts' buffers: t, then each series (errors [mm, mrad], tensions [N], torques [N·m]). */
debug.cableSeries = (i) => cableCharts[i].views().map((a) => Array.from(a));
/** Closes the session's WebSocket (it reconnects by itself): what the page does while it is down. */
debug.dropConnection = () => client.ws.close();
/** The chart buffers of the q chart: t, q [deg], reference [deg]. */
debug.qSeries = () => charts[0].views().map((a) => Array.from(a));

window.addEventListener("error", (e) => debug.errors.push(String(e.message)));
resize();
placeCamera();
requestAnimationFrame(render);
start().catch((e) => { setConnection("failed", e.message); debug.errors.push(e.message); });
