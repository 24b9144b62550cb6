// The dashboard's page of a flexible mechanism (layout.system "mechanism", layout.scene):
// its BeamView, mode shapes, live charts, the step table, the u-pick / exaggeration /
// mode-shape controls, and the node drag (a spring pull, at most TIP_PULL_MAX).
//
// A system page (this one and CablePage, cable_page.js; main.js holds one of each):
//   constructor(ctx) ctx: what the page shares with main.js:
//                      { scene3, camera, canvas, debug (window.__flexlab), $ (by id),
//                        send(cmd) → Promise (the session's command), reply(el, promise) → Promise<bool>,
//                        markDirty() (the 3D view needs a redraw), isControl(), isHardware(),
//                        layout() (the session's layout, or null), historySeconds [s],
//                        spanSeconds() → [s], showPoseSource(source, text), showReference(ref [rad]),
//                        freezeCharts(on) }
//   charts            its LiveChart array (main.js: freeze, span, PNG export)
//   orbit             the camera's default {az, el [rad], r [m], target [x, y, z] m}
//   title             the document's title; stiffness: the drag stiffness's default [N/m] (a string)
//   hasAnalysis       true: the Bode, loop and robust panels are about this system
//   dragTarget        what a drag pulls ("a node"), for the hints
//   show(on)          shows/hides its elements (.lshape-only) and 3D group
//   onLayout(l)       makes/updates its view and charts
//   onFrame(f, l, x)  draws a frame (x: the frame's state or null); main.js then feeds the charts
//   onStatus(s)       its status panels (the step table, the solve-time title, freeze after a step)
//   draw()            each animation frame: its charts (and the baseline overlay)
//   torqueChart()     {chart, title}: the chart of the motor torques (main.js: its limit lines)
//   pulse([fx, fy, fz]) → {node, force}: the apply_force command's target [N]
//   pointerDown(ev, ray) → true if it grabbed something (a drag); pointerMove(ev, ray); pointerUp()
//   dragHint()        the text of #drag-hint on a simulated session
// Its window.__flexlab helpers: charts, qSeries, nodeOnScreen, drawnNode, rigidNode,
// referenceNode; it sets q, u25, q_frame, refOffset, liveForce, maxLiveForce,
// springTarget, mode, stepTable, baseline.
import * as THREE from "/node_modules/three/build/three.module.js";
import { BeamView } from "./beam_view.js";
import { LiveChart } from "./charts.js";
import { ModeAnimator } from "./modes.js";
import { StepTable } from "./step_table.js";
import { Baseline } from "./baseline.js";

const DEG = Math.PI / 180;
// 10 N on the tip bends it ~3 mm (a 2 N pulse moves u25 0.5 mm); 38 N was reachable.
const TIP_PULL_MAX = 10;  // [N]
// The live load's columns: the 3D view's force arrow and the tip-force chart read them.
const LIVE_FORCE = ["live.node", "live.fx", "live.fy", "live.fz"];

// A chart's column for a state label: the true state (a simulated rig), else the
// measurement, else the estimate (a hardware session has no true.* columns).
function pickColumn(l, label) {
  return ["true.", "y.", "est."].map((p) => p + label).find((c) => l.columns.includes(c)) ?? `true.${label}`;
}
const SOURCE = { "true.": "", "y.": " measured", "est.": " estimated" };
const sourceOf = (column) => SOURCE[column.slice(0, column.indexOf(".") + 1)] ?? "";

// The compliant controller's shifted reference, ref.0 + ctrl.hybrid.delta (control/hybrid_force.h;
// a live session reserves the column, NaN under any other law: then nothing is drawn).
function compliantReference(l) {
  const ir = l.columns.indexOf("ref.0"), id = l.columns.indexOf("ctrl.hybrid.delta");
  return ir < 0 || id < 0 ? null : (tel, o) => tel[o + ir] + tel[o + id];
}

// The live force's component along the direction of increasing q at the node it acts
// on (axis × radius, the first joint's): what a force estimator about the motor axis sees.
// viewOf: the BeamView now (its rigid poses), or null.
function tangentialForce(l, viewOf) {
  const c = (n) => l.columns.indexOf(n), ix = c("live.fx"), iy = c("live.fy"), iz = c("live.fz"), inode = c("live.node");
  const j = l.scene.joints[0];
  if (ix < 0 || inode < 0 || !j) return null;
  const a = new THREE.Vector3(...j.axis0), p0 = new THREE.Vector3(...j.point0), r = new THREE.Vector3(), t = new THREE.Vector3();
  return (tel, o) => {
    const view = viewOf();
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

export class MechanismPage {
  constructor(ctx) {
    this.ctx = ctx;
    const { $, debug } = ctx;
    this.charts = (debug.charts = []);  // joint angle, torque, elastic DOF, solve time, tip force
    this.orbit = { az: 0.6, el: 0.35, r: 1.6, target: [0, 0.25, 0.25] };  // about the mechanism's centre
    this.title = "FlexLab — live L-shape";
    this.stiffness = "200";
    this.hasAnalysis = true;
    this.dragTarget = "a node";
    this.view = null;       // the BeamView (made with the first mechanism layout)
    this.modes = null;      // its ModeAnimator
    this.shown = false;
    this.refOffset = null;  // reference − q [rad], for the reference ghost
    this.lastLook = "";     // what the 3D view showed last (time, exaggeration, reference)
    this.stepTable = null;  // made with the joint-angle chart (its baseline draws there)
    this.baseline = null;
    this.lastStepSeen = null;  // the newest step report's index seen (freeze after a step)
    this.drag = null;       // {node (1-based), offset}: the node being pulled
    this.lastSent = 0;      // [ms] when the drag's last spring_pull was sent
    this.plane = new THREE.Plane();  // the drag's plane: through the node, facing the camera
    this.hit = new THREE.Vector3();

    $("exaggeration").addEventListener("input", () => {
      $("exaggeration-value").textContent = `×${$("exaggeration").value}`;
      if (this.view) this.view.exaggeration = Number($("exaggeration").value);  // drawn with the next frame
    });
    $("exaggerate-sag").addEventListener("change", () => {
      $("exaggeration-base").textContent = $("exaggerate-sag").checked ? "about the undeformed pose" : "about the static sag";
    });
    $("load-modes").addEventListener("click", async () => {
      if (!this.modes) return;
      try {
        const list = await this.modes.load(ctx.layout().mechanism, debug.q ?? Math.PI / 2);
        $("mode").replaceChildren(new Option("none (live)", ""), ...list.map((m) =>
          new Option(`${m.index + 1}: ${m.oscillatory ? m.frequency_hz.toFixed(2) + " Hz" : "real, " + m.eigenvalue[0].toFixed(2) + " 1/s"}`, String(m.index))));
        $("mode-info").textContent = `${list.length} modes at q = ${((debug.q ?? Math.PI / 2) / DEG).toFixed(1)}°`;
      } catch (e) {
        $("mode-info").textContent = `modes: ${e.message}`;
      }
    });
    $("mode").addEventListener("change", () => {
      const v = $("mode").value, modes = this.modes;
      if (!modes) return;
      modes.select(v === "" ? null : Number(v));
      $("mode-info").textContent = modes.mode ? `mode ${Number(v) + 1}: ${modes.mode.frequency.toFixed(3)} Hz (animated at 1 Hz)` : "";
      debug.mode = modes.mode ? modes.mode.frequency : null;
    });
    $("u-pick").addEventListener("change", async () => {
      const l = ctx.layout();
      if (!l || !this.shown || !this.charts.length) return;
      const u = $("u-pick").value, c = pickColumn(l, u);
      // The frames must carry the new column before the chart reads it: every sample after the switch.
      this.charts[2].series[0].column = c;
      await ctx.resubscribe();
      if (ctx.layout() === l) this.charts[2].setSeries(0, `${u}${sourceOf(c)}`, c, l);
    });

    /** Where node n (1-based) is on the canvas, in page pixels (for tests and tools). */
    debug.nodeOnScreen = (n) => {
      const p = this.view.nodePosition(n - 1).clone().project(ctx.camera), r = ctx.canvas.getBoundingClientRect();
      return { x: r.left + ((p.x + 1) / 2) * r.width, y: r.top + ((1 - p.y) / 2) * r.height };
    };
    /** Node n (1-based) as drawn (exaggerated), [x, y, z] m. */
    debug.drawnNode = (n) => this.view.nodePosition(n - 1).toArray();
    /** Node n (1-based) of the rigid (ERLS) pose and of the reference ghost, [x, y, z] m. */
    debug.rigidNode = (n) => this.view.rpos[n - 1].toArray();
    debug.referenceNode = (n) => this.view.referencePosition(n - 1).toArray();
    /** The chart buffers of the q chart: t, q [deg], reference [deg]. */
    debug.qSeries = () => this.charts[0].views().map((a) => Array.from(a));
  }

  show(on) {
    this.shown = on;
    for (const el of document.querySelectorAll(".lshape-only")) el.hidden = !on;
    if (this.view) this.view.group.visible = on;
    if (on) this.lastLook = "";  // the first frame shown is drawn
  }

  onLayout(l) {
    const { $, scene3 } = this.ctx, charts = this.charts, H = this.ctx.historySeconds;
    if (!this.view) {
      this.view = new BeamView(scene3, l.scene);
      this.modes = new ModeAnimator(l.scene);
      this.view.exaggeration = Number($("exaggeration").value);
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
        { label: "compliant reference [deg]", derive: compliantReference, uses: ["ref.0", "ctrl.hybrid.delta"], scale: 1 / DEG, stroke: "#e09020" }], H, Ts, "deg", 0.01));
      charts.push(new LiveChart($("chart-tau"), "motor torque", [
        { label: "τ [N·m]", column: "tau.0", stroke: "#208040" },
        { label: "command [N·m]", column: "cmd.0", stroke: "#a0a0a0" }], H, Ts, "N·m", 0.01));
      charts.push(new LiveChart($("chart-u"), "elastic DOF", [
        { label: $("u-pick").value, column: "true." + $("u-pick").value, scale: 1000, stroke: "#8040a0" }], H, Ts, "mm or mrad", 1e-3));
      charts.push(new LiveChart($("chart-solve"), "controller solve time", [
        { label: "MPC QP [µs]", column: "ctrl.mpc.solve_us", stroke: "#c08020" }], H, Ts, "µs", 10));
      charts.push(new LiveChart($("chart-force"), "tip force", [
        { label: "applied, tangential [N]", derive: (ll) => tangentialForce(ll, () => this.view), uses: LIVE_FORCE, stroke: "#c04040" },
        { label: "estimated [N]", column: "ctrl.force.estimate", stroke: "#2060c0" },
        { label: "|applied| [N]", derive: forceMagnitude, uses: LIVE_FORCE, stroke: "#bbbbbb" }], H, Ts, "N", 0.1));
    }
    charts.forEach((c) => c.setSpan(this.ctx.spanSeconds()));
    const qc = pickColumn(l, "q"), uc = pickColumn(l, $("u-pick").value);
    charts[0].setSeries(0, `q${sourceOf(qc)} [deg]`, qc);
    charts[2].setSeries(0, `${$("u-pick").value}${sourceOf(uc)}`, uc);
    charts.forEach((c) => c.setLayout(l));
    charts[4].setTitle(charts[4].complete() ? "tip force: applied (tangential) and estimated"
      : "tip force applied (estimate: run the preset live_lshape_compliant)");
    $("node").max = l.scene.nodes.length;
    if (l.scene.tip_node) $("node").value = l.scene.tip_node;
  }

  onFrame(f, l, x) {
    const { $, debug } = this.ctx, view = this.view;
    let source = l.state_source;
    if (x) debug.q = x[x.length - 1];  // q is the last state label
    if (x) debug.u25 = x[l.state_labels.indexOf("u25")];
    if (!view) return;
    const iref = l.columns.indexOf("ref.0");
    if (f.rows && iref >= 0 && x) {
      const ref = f.telemetry[(f.rows - 1) * f.cols + iref];
      this.refOffset = ref - x[x.length - 1];
      this.ctx.showReference(ref);
    }
    // Node poses: the frame's (the server draws the true state, the controller's estimate,
    // or the measured state when the rig measures every state: docs/protocol.md §5).
    const poses = f.nodes ? f.poses : null, rigid = f.nodes ? f.rigidPoses : null;
    if (!poses && (f.rows || f.stateSize)) source = "none";  // rows but no state to draw
    if (poses || source === "none") {
      this.ctx.showPoseSource(source, !this.ctx.isHardware() ? "" : source === "none" ? " · no state estimate: the 3D view is not updated"
        : ` · drawn from the ${source === "measured" ? "measured state" : "controller's estimate"}`);
    }
    const sag = $("exaggerate-sag").checked;
    const modal = poses && this.modes ? this.modes.poses(rigid, performance.now() / 1000) : null;
    if (modal) view.update(modal, rigid, 1);  // a mode: drawn about the rigid pose, true scale
    else if (poses) view.update(poses, rigid, view.exaggeration, this.refOffset, sag ? rigid : f.equilibriumPoses);
    // Redraw when the picture changed: new rows, a mode, another exaggeration or reference.
    const look = `${f.t}|${view.exaggeration}|${this.refOffset}|${sag}`;
    if (modal || look !== this.lastLook) this.ctx.markDirty();
    this.lastLook = look;
    debug.q_frame = x ? x[x.length - 1] : null;
    debug.refOffset = this.refOffset;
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

  /** The layout columns this page reads: its charts', the reference and the live load (the subscription). */
  columns(l) {
    const wanted = new Set([...this.charts.flatMap((c) => c.columns(l)), "ref.0", ...LIVE_FORCE]);
    return l.columns.filter((c) => wanted.has(c));
  }

  onStatus(s) {
    if (!this.charts.length) return;
    const { $, debug } = this.ctx;
    this.showSolveTitle(s.controller?.type);
    this.stepTable ??= (debug.stepTable = new StepTable($("steps-table"), $("steps-note"), (this.baseline = debug.baseline = new Baseline(this.charts[0]))));
    this.stepTable.show(s);
    this.freezeAfterStep(s.steps);
  }

  // Only the MPC reports a solve time (ctrl.mpc.solve_us: a live session reserves the
  // column, NaN under any other controller; docs/protocol.md): the title says which runs.
  showSolveTitle(type) {
    const chart = this.charts[3];
    if (!chart) return;
    const title = type === "mpc" && chart.complete() ? "controller solve time (MPC QP)"
      : `solve time: none reported (${type ?? "this controller"}: only the MPC reports one)`;
    chart.setTitle(title);  // (a no-op when unchanged)
  }

  // "freeze after a step": when a new step report arrives (its record complete), the charts
  // stop on it; "scroll charts" goes on.
  freezeAfterStep(steps) {
    const newest = steps?.length ? steps[steps.length - 1].index : 0;
    if (this.lastStepSeen !== null && newest > this.lastStepSeen && this.ctx.$("auto-freeze").checked && !this.charts[0]?.frozen) {
      this.ctx.freezeCharts(true);
      this.ctx.debug.autoFrozen = newest;
    }
    this.lastStepSeen = newest;
  }

  draw() {
    this.baseline?.update();
    this.charts.forEach((c) => c.draw());
  }

  torqueChart() { return { chart: this.charts[1], title: "motor torque" }; }

  pulse([fx, fy, fz]) { return { node: Number(this.ctx.$("node").value), force: [fx, fy, fz] }; }

  dragHint() { return `drag ${this.dragTarget} to pull it (at most ${TIP_PULL_MAX} N)`; }

  // Drag a node: a spring pull towards the mouse (MuJoCo-style), released on mouse up.
  pointerDown(ev, ray) {
    const view = this.view, ctx = this.ctx;
    const hits = view ? ray.intersectObjects(view.bars.map((b) => b.mesh)) : [];
    if (!hits.length || !ctx.isControl() || ctx.isHardware()) return false;
    const nodes = ctx.layout().scene.nodes;
    let best = 0, bestD = Infinity;
    for (let i = 0; i < view.nodes; i++) {
      const dd = view.nodePosition(i).distanceTo(hits[0].point);
      if (dd < bestD && !nodes[i].fixed) { best = i; bestD = dd; }
    }
    // The spring pulls the node's true position; the drawing is exaggerated, so the
    // target is the true position moved as the mouse moves from the drawn node.
    this.drag = { node: best + 1, offset: view.nodePosition(best).clone().sub(view.truePosition(best)) };
    this.plane.setFromNormalAndCoplanarPoint(ctx.camera.getWorldDirection(new THREE.Vector3()), view.nodePosition(best));
    return true;
  }

  pointerMove(ev, ray) {
    const drag = this.drag, hit = this.hit, { $, debug } = this.ctx;
    if (!drag || performance.now() - this.lastSent <= 50) return;
    if (!ray.ray.intersectPlane(this.plane, hit)) return;
    hit.sub(drag.offset);
    // At most TIP_PULL_MAX: the target within TIP_PULL_MAX / k of the node's true position.
    const node = this.view.truePosition(drag.node - 1), k = Number($("stiffness").value);
    const reach = TIP_PULL_MAX / Math.max(k, 1e-9), d = hit.distanceTo(node);
    if (d > reach) hit.sub(node).multiplyScalar(reach / d).add(node);
    debug.springTarget = [hit.x, hit.y, hit.z];
    this.lastSent = performance.now();
    this.ctx.send({ cmd: "spring_pull", node: drag.node, target: [hit.x, hit.y, hit.z], stiffness: Number($("stiffness").value), damping: 2 })
      .catch((e) => { $("force-reply").textContent = `${e.field}: ${e.detail}`; });
  }

  pointerUp() {
    if (this.drag) this.ctx.send({ cmd: "release" }).catch(() => {});
    this.drag = null;
  }
}
