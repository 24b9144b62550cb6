// The dashboard's page of the planar cable robot (layout.system "cable_robot", layout.cable,
// thesis ch. 7): its CableView (the disc's trace, tensions coloured), the tension scale,
// its charts (tracking error, tensions, torques), the lap table, the workspace buttons,
// and the disc drag (a spring pull in the robot's plane, at most CABLE_PULL_MAX).
//
// A system page: the same interface as MechanismPage (mechanism_page.js says it whole):
//   constructor(ctx), charts, orbit, title, stiffness, hasAnalysis, dragTarget, show(on),
//   onLayout(l), onFrame(f, l, x), onStatus(s), draw(), torqueChart(), pulse([fx, fy, fz]),
//   pointerDown(ev, ray) → grabbed, pointerMove(ev, ray), pointerUp(), dragHint().
// Its window.__flexlab helpers: cableCharts, cableOnScreen, cableSeries; it sets cable,
// liveForce, springTarget, springFrom, springWanted, workspace, lapTable.
import * as THREE from "/node_modules/three/build/three.module.js";
import { CABLE_COLOURS, CableView, PLANE_Y, tensionGradient, toRobot } from "./cable_view.js";
import { LiveChart } from "./charts.js";
import { robotWorkspace } from "./protocol.js";
import { LapTable } from "./lap_table.js";

// Grab the disc: the spring's target moves on the robot's plane and is sent in the
// robot's coordinates (x, y, 0) [m], node 1 = the disc centre. Its cables pull 3.5 N at
// most, and a pull they cannot hold spins the disc until the run faults: the target is
// kept within CABLE_PULL_MAX / k of the disc, sent again as the disc moves.
const CABLE_PULL_MAX = 2;  // [N]
const TRACE_DT = 0.005;    // [s] between the trace's points
const CABLE_POSE = ["x", "y", "theta"];
// A pose column: the true state (a simulated rig), else the controller's estimate.
const poseColumn = (l, k) => [`true.${CABLE_POSE[k]}`, `ctrl.p_hat.${CABLE_POSE[k]}`].find((c) => l.columns.includes(c)) ?? `true.${CABLE_POSE[k]}`;
// A tracking error e = pose − reference (ref.0 … ref.2 = x, y, θ), ×1000 on the chart: mm, mrad.
const trackingError = (k) => (l) => {
  const ip = l.columns.indexOf(poseColumn(l, k)), ir = l.columns.indexOf(`ref.${k}`);
  return ip < 0 || ir < 0 ? null : (tel, o) => tel[o + ip] - tel[o + ir];
};

// What trackingError(k) reads in layout l: its pose column and ref.k.
const trackingUses = (k) => (l) => [poseColumn(l, k), `ref.${k}`];

export class CablePage {
  constructor(ctx) {
    this.ctx = ctx;
    const { $, debug } = ctx;
    this.charts = (debug.cableCharts = []);  // tracking error, tensions, torques
    this.orbit = { az: 0, el: 1.3, r: 1.05, target: [0, PLANE_Y, 0.03] };  // looking down on the robot's (horizontal) plane
    this.title = "FlexLab — live cable robot";
    // A spring on a 0.1 kg disc held by 0.5…3.5 N cables: softer than on the arm's tip.
    this.stiffness = "20";
    this.hasAnalysis = false;  // (no Bode, loop or robust analysis: #cable-note says why)
    this.dragTarget = "the disc";
    this.view = null;        // the CableView (made with a cable layout)
    this.key = "";           // the layout.cable it was made of (JSON)
    this.cc = null;          // the cable layout's column indices
    this.shown = false;
    this.traceT = -Infinity; // t [s] of the trace's last point
    this.lastLook = "";      // what the 3D view showed last (time, pose, tensions)
    this.drag = null;        // {offset [m], wanted [x, y] m}: the disc being pulled
    this.lastSent = 0;       // [ms] when the drag's last spring_pull was sent
    this.plane = new THREE.Plane(new THREE.Vector3(0, 1, 0), -PLANE_Y);  // the robot's plane
    this.hit = new THREE.Vector3();
    this.lapTable = (debug.lapTable = new LapTable($("laps-table"), $("laps-note")));

    // The wrench-feasible workspace for a wrench box, at the disc's θ now
    // (GET /api/robots/{name}/workspace), drawn on the table until hidden or the run changes.
    $("ws-show").addEventListener("click", () => {
      const view = this.view;
      if (!view || !this.shown) return;
      const theta = view.pose[2] * 180 / Math.PI, f = Number($("ws-force").value), m = Number($("ws-moment").value);
      let text = "";
      const shown = robotWorkspace(ctx.layout().mechanism, theta.toFixed(3), [f, f, m]).then((map) => {
        this.view.showWorkspace(map);
        debug.workspace = { cells: map.feasible_cells, of: map.x.length * map.y.length, theta, wrench: map.wrench };
        text = `✓ feasible in ${map.feasible_cells} of ${map.x.length * map.y.length} cells (green)`;
        ctx.markDirty();
      });
      ctx.reply($("ws-reply"), shown).then((ok) => { if (ok) $("ws-reply").textContent = text; });
    });
    $("ws-hide").addEventListener("click", () => { this.view?.showWorkspace(null); debug.workspace = null; ctx.markDirty(); });

    /** Where the cable robot is drawn on the canvas, in page pixels: the disc centre, each cable's midpoint, the reference point. */
    debug.cableOnScreen = () => {
      const r = ctx.canvas.getBoundingClientRect(), view = this.view;
      const screen = (v) => {
        const p = v.project(ctx.camera);
        return { x: r.left + ((p.x + 1) / 2) * r.width, y: r.top + ((1 - p.y) / 2) * r.height };
      };
      return { disc: screen(view.discWorld()), cables: view.cables.map((_, i) => screen(view.cableMidWorld(i))),
        ref: screen(view.ref.position.clone()) };
    };
    /** The cable charts' buffers: t, then each series (errors [mm, mrad], tensions [N], torques [N·m]). */
    debug.cableSeries = (i) => this.charts[i].views().map((a) => Array.from(a));
  }

  show(on) {
    this.shown = on;
    for (const el of document.querySelectorAll(".cable-only")) el.hidden = !on;
    if (this.view) this.view.group.visible = on;
    if (on) this.lastLook = "";  // the first frame shown is drawn
  }

  onLayout(l) {
    const { $, scene3 } = this.ctx, charts = this.charts, H = this.ctx.historySeconds;
    const c = l.cable, key = JSON.stringify(c);
    if (!this.view || key !== this.key) {
      this.view?.dispose();
      this.view = new CableView(scene3, c);
      this.key = key;
      this.showTensionScale(c);
    }
    this.view.clearTrace();
    this.traceT = -Infinity;
    const m = c.pulleys.length, idx = (n) => l.columns.indexOf(n);
    this.cc = {
      pose: [0, 1, 2].map((k) => idx(poseColumn(l, k))), ref: [0, 1, 2].map((k) => idx(`ref.${k}`)),
      T: Array.from({ length: m }, (_, i) => idx(`ctrl.T${i + 1}`)), feasible: idx("ctrl.feasible"), margin: idx("ctrl.margin"),
      node: idx("live.node"), fx: idx("live.fx"), fy: idx("live.fy"), t: idx("t"),
      poseSource: poseColumn(l, 0).startsWith("ctrl.") ? "estimate" : "true",
    };
    if (!charts.length) {
      const Ts = l.Ts;
      charts.push(new LiveChart($("chart-cable-error"), "tracking error (pose − reference)", [
        { label: "x [mm]", derive: trackingError(0), uses: trackingUses(0), scale: 1000, stroke: "#2060c0" },
        { label: "y [mm]", derive: trackingError(1), uses: trackingUses(1), scale: 1000, stroke: "#c04040" },
        { label: "θ [mrad]", derive: trackingError(2), uses: trackingUses(2), scale: 1000, stroke: "#208040" }], H, Ts, "mm, mrad", 1e-3));
      charts.push(new LiveChart($("chart-cable-tension"), "cable tensions", Array.from({ length: m }, (_, i) => (
        { label: `T${i + 1} [N]`, column: `ctrl.T${i + 1}`, stroke: CABLE_COLOURS[i % CABLE_COLOURS.length] })), H, Ts, "N", 0.01));
      charts.push(new LiveChart($("chart-cable-tau"), "motor torques", Array.from({ length: m }, (_, i) => (
        { label: `τ${i + 1} [N·m]`, column: `tau.${i}`, stroke: CABLE_COLOURS[i % CABLE_COLOURS.length] })), H, Ts, "N·m", 1e-4));
    }
    charts.forEach((ch) => { ch.setLayout(l); ch.setSpan(this.ctx.spanSeconds()); });
    charts[1].setLimits([c.tension_min, c.tension_max]);
    charts[1].setTitle(`commanded cable tensions (limits ${c.tension_min} and ${c.tension_max} N, dashed)`);
    charts[0].setTitle(charts[0].complete() ? `tracking error (${poseColumn(l, 0).startsWith("true.") ? "true" : "estimated"} pose − reference)`
      : "tracking error: no reference pose in this run");
  }

  // The tension scale's legend: the gradient and its ends, T_min and T_max [N].
  showTensionScale(c) {
    const { $ } = this.ctx;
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
  // Each cable's tension [N] and colour, its limits, and the wrench's feasibility and margin [N].
  showTensions(v) {
    const { $ } = this.ctx, spans = $("tension-values").children;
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

  onFrame(f, l, x) {
    const view = this.view, cc = this.cc, { $, debug } = this.ctx;
    if (!view || !cc) return;
    const tel = f.telemetry, C = f.cols;
    // The trace: a point per 5 ms of the rows' pose.
    if (cc.pose[0] >= 0) {
      for (let r = 0; r < f.rows; r++) {
        const o = r * C, t = tel[o + cc.t];
        if (t < this.traceT) this.traceT = -Infinity;  // a new run's rows
        const px = tel[o + cc.pose[0]], py = tel[o + cc.pose[1]];
        // (NaN: the rows before this page's subscription reached the new run, docs/protocol.md §3.8)
        if (t - this.traceT >= TRACE_DT - 1e-9 && Number.isFinite(px) && Number.isFinite(py)) {
          view.pushTrace(px, py);
          this.traceT = t;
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
      view.showForce(fx, fy);
      $("force-now").textContent = at(cc.node) ? `${v.liveForce.toFixed(2)} N on the disc` : "no force";
    }
    // The disc: the frame's state (x, y, θ first), else the newest row's pose (on a rig, the
    // controller's estimate ctrl.p_hat.*).
    const pose = x ? [x[0], x[1], x[2]] : v.row?.pose;
    const source = x ? l.state_source : cc.poseSource;
    this.ctx.showPoseSource(source, !this.ctx.isHardware() || source === "true" ? "" : source === "estimate" ? " · drawn from the controller's estimate"
      : source === "measured" ? " · drawn from the measured state" : "");
    if (!pose || !pose.every(Number.isFinite)) return;
    const look = `${f.t}|${pose.join()}|${v.tensions?.join()}`;
    if (look === this.lastLook) return;
    this.lastLook = look;
    view.update(pose[0], pose[1], pose[2], v.tensions ?? null, v.feasible ?? true, v.ref ?? null);
    this.ctx.markDirty();
    if (this.drag && performance.now() - this.lastSent > 50) this.sendPull();  // the disc moved: the target with it
    Object.assign(v, {
      drawn: view.drawn, disc: [...view.pose], colours: [...view.colours], atLimit: [...view.atLimit],
      cables: view.cables.filter((m) => m.visible).length, trace: view.traceCount,
      rimPoints: view.rimPoints.map((p) => [...p]), pulleyPoints: view.pulleyPoints.map((p) => [...p]),
    });
    this.showTensions({ tensions: view.tensions, colours: view.colours, atLimit: view.atLimit, feasible: view.feasible, margin: v.margin ?? NaN });
  }

  onStatus(s) { this.lapTable.show(s); }

  /** The layout columns this page reads: its charts' and the ones onFrame reads (the subscription). */
  columns(l) {
    const m = l.cable.pulleys.length;
    const own = [0, 1, 2].flatMap((k) => [poseColumn(l, k), `ref.${k}`]).concat(
      Array.from({ length: m }, (_, i) => `ctrl.T${i + 1}`), ["ctrl.feasible", "ctrl.margin", "live.node", "live.fx", "live.fy", "t"]);
    const wanted = new Set([...this.charts.flatMap((c) => c.columns(l)), ...own]);
    return l.columns.filter((c) => wanted.has(c));
  }

  draw() { this.charts.forEach((c) => c.draw()); }

  torqueChart() { return { chart: this.charts[2], title: "motor torques" }; }

  // A force pulse on the disc (node 1), in the robot's plane.
  pulse([fx, fy]) { return { node: 1, force: [fx, fy, 0] }; }

  dragHint() { return `drag the disc to pull it (at most ${CABLE_PULL_MAX} N)`; }

  // The spring's target: towards where the mouse wants the disc, at most CABLE_PULL_MAX / k away.
  sendPull() {
    const drag = this.drag, view = this.view, { $, debug } = this.ctx;
    if (!drag?.wanted || !view) return;
    const k = Number($("stiffness").value), [px, py] = view.pose;
    let dx = drag.wanted[0] - px, dy = drag.wanted[1] - py;
    const d = Math.hypot(dx, dy), reach = k > 0 ? CABLE_PULL_MAX / k : Infinity;
    if (d > reach) { dx *= reach / d; dy *= reach / d; }
    const target = (debug.springTarget = [px + dx, py + dy]);
    debug.springFrom = [px, py];  // the disc's pose the target was kept near
    this.lastSent = performance.now();
    view.showSpring(target);
    this.ctx.markDirty();
    this.ctx.send({ cmd: "spring_pull", node: 1, target: [target[0], target[1], 0], stiffness: k, damping: 2 })
      .catch((e) => { $("force-reply").textContent = e.field ? `${e.field}: ${e.detail}` : e.detail; });
  }

  pointerDown(ev, ray) {
    const view = this.view, ctx = this.ctx, hit = this.hit;
    const grabbed = view && ctx.isControl() && !ctx.isHardware() && ray.intersectObjects(view.pickables()).length &&
      ray.ray.intersectPlane(this.plane, hit);
    if (!grabbed) return false;
    const [hx, hy] = toRobot(hit), [dx, dy] = view.pose;
    this.drag = { offset: [hx - dx, hy - dy] };
    return true;
  }

  pointerMove(ev, ray) {
    const drag = this.drag, hit = this.hit;
    if (!drag || !ray.ray.intersectPlane(this.plane, hit)) return;
    const [hx, hy] = toRobot(hit);
    drag.wanted = this.ctx.debug.springWanted = [hx - drag.offset[0], hy - drag.offset[1]];
    if (performance.now() - this.lastSent > 50) this.sendPull();
  }

  pointerUp() {
    if (!this.drag) return;
    this.ctx.send({ cmd: "release" }).catch(() => {});
    this.view?.showSpring(null);
    this.ctx.debug.springTarget = this.ctx.debug.springWanted = null;
    this.ctx.markDirty();
    this.drag = null;
  }
}
