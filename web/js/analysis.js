// Analysis of the linear model at the present angle (GET /api/bode, server/model_export.h):
// Bode plots (magnitude [dB], phase [deg] over ω [rad/s], log axis) of the torque to
// each output, and the pole map (the eigenvalues of F, × in the complex plane,
// within a chosen radius [rad/s]; the running design's closed loop, ○, from loop_panel.js).
import uPlot from "/node_modules/uplot/dist/uPlot.esm.js";
import { followWidth } from "./chart_width.js";

const COLOURS = ["#2060c0", "#8040a0", "#208040", "#c04040"];

/**
 * The phase as drawn [deg]: the server's (GET /api/bode: continuous along ω, a lightly
 * damped pair counted ±180° the way it turns; control/frequency_response.h) shifted by
 * whole turns to start in (−270°, 90°] — a rigid mode at −180°, a lag negative. null is NaN.
 */
export function displayPhase(phase) {
  const out = phase.map((v) => (v === null ? NaN : v));
  const first = out.find(Number.isFinite);
  const shift = first === undefined ? 0 : -360 * Math.ceil((first - 90) / 360);
  return out.map((v) => v + shift);
}

export class Analysis {
  /** magEl, phaseEl: chart containers; poleCanvas: a <canvas> for the pole map. */
  constructor(magEl, phaseEl, poleCanvas) {
    this.magEl = magEl;
    this.phaseEl = phaseEl;
    this.canvas = poleCanvas;
    this.plots = [];
    this.data = null;
    this.radius = 1000;
    this.closed = [];  // the running design's closed-loop poles (s-plane) [[re, im], …]
  }

  /** Draws these closed-loop poles [[re, im], …] [1/s] too (circles; [] for none). */
  setClosedLoop(poles) {
    this.closed = poles;
    this.drawPoles();
  }

  /** Fetches and draws: mechanism name, q [rad], outputs (state labels). */
  async load(mechanism, q, outputs = ["q", "u25"]) {
    const url = `/api/bode?mechanism=${encodeURIComponent(mechanism)}&q=${(q * 180 / Math.PI).toFixed(6)}` +
      `&outputs=${outputs.join(",")}&w_min=1&w_max=10000&points=600`;
    const res = await fetch(url);
    const j = await res.json();
    if (!res.ok) throw new Error(j.field ? `${j.field}: ${j.detail}` : j.error);
    this.data = j;
    this.plots.forEach((p) => p.destroy());
    const w = j.omega_rad_s;
    const make = (el, title, key, unit) => followWidth(new uPlot({
      title, width: el.clientWidth || 500, height: 200,
      scales: { x: { time: false, distr: 3 } },
      axes: [{ label: "ω [rad/s]" }, { label: unit }],
      series: [{ label: "ω" }, ...j.outputs.map((o, i) => ({ label: `${j.input} → ${o.label}`, stroke: COLOURS[i % 4], width: 1.5 }))],
    }, [w, ...j.outputs.map((o) => (key === "phase_deg" ? displayPhase(o[key]) : o[key].map((v) => (v === null ? NaN : v))))], el), el);
    this.plots = [make(this.magEl, "Bode magnitude", "magnitude_db", "dB"), make(this.phaseEl, "Bode phase", "phase_deg", "deg")];
    this.drawPoles();
    return j;
  }

  /** Redraws the pole map showing poles with |λ| ≤ radius [rad/s]; returns how many. */
  drawPoles(radius = this.radius) {
    this.radius = radius;
    const c = this.canvas, ctx = c.getContext("2d");
    const W = (c.width = c.clientWidth || 300), H = (c.height = c.clientHeight || 240);
    ctx.clearRect(0, 0, W, H);
    if (!this.data && !this.closed.length) return 0;
    const poles = (this.data?.poles ?? []).filter(([re, im]) => Math.hypot(re, im) <= radius);
    const closed = this.closed.filter(([re, im]) => Math.hypot(re, im) <= radius);
    const all = [...poles, ...closed];
    const reMin = Math.min(-1, ...all.map((p) => p[0])), reMax = Math.max(1, ...all.map((p) => p[0]));
    const imMax = Math.max(1, ...all.map((p) => Math.abs(p[1])));
    const m = 40, sx = (W - 2 * m) / (reMax - reMin) / 1.1, sy = (H - 2 * m) / (2 * imMax) / 1.1;
    const X = (re) => m + (re - reMin * 1.05) * sx, Y = (im) => H / 2 - im * sy;
    ctx.strokeStyle = "#bbb";
    ctx.beginPath();
    ctx.moveTo(m, H / 2); ctx.lineTo(W - m, H / 2);  // real axis
    ctx.moveTo(X(0), m / 2); ctx.lineTo(X(0), H - m / 2);  // imaginary axis
    ctx.stroke();
    ctx.fillStyle = "#555";
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillText(`Re [1/s]  ${reMin.toPrecision(3)} … ${reMax.toPrecision(3)}`, m, H - 6);
    ctx.fillText(`Im ±${imMax.toPrecision(3)} rad/s`, X(0) + 4, m - 4);
    ctx.strokeStyle = "#c04040";
    for (const [re, im] of poles) {
      const x = X(re), y = Y(im);
      ctx.beginPath();
      ctx.moveTo(x - 4, y - 4); ctx.lineTo(x + 4, y + 4);
      ctx.moveTo(x - 4, y + 4); ctx.lineTo(x + 4, y - 4);
      ctx.stroke();
    }
    ctx.strokeStyle = "#2060c0";
    for (const [re, im] of closed) {
      ctx.beginPath();
      ctx.arc(X(re), Y(im), 4, 0, 2 * Math.PI);
      ctx.stroke();
    }
    if (this.data) {
      ctx.fillText(`× open loop: ${poles.length} of ${this.data.poles.length} poles with |λ| ≤ ${radius} rad/s` +
        (poles.some(([re]) => re > 0) ? "; unstable ones (Re > 0)" : ""), 6, 14);
    }
    if (this.closed.length) {
      ctx.fillStyle = "#2060c0";
      ctx.fillText(`○ closed loop: ${closed.length} of ${this.closed.length}` +
        (closed.some(([re]) => re > 1e-9) ? "; unstable ones (Re > 0)" : ""), 6, 28);
    }
    return poles.length;
  }

  /** The phase curves as drawn [deg], one per output. */
  phases() { return this.plots.length ? this.plots[1].data.slice(1) : []; }

  /** The chart canvases (for a PNG of the charts). */
  canvases() { return this.plots.map((p) => p.ctx.canvas); }
}
