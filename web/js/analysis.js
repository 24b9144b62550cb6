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

// Round tick values between lo and hi: a step of 1, 2 or 5 × 10^k, about five of them.
export function ticks(lo, hi, want = 5) {
  const raw = (hi - lo) / want, k = 10 ** Math.floor(Math.log10(raw)), f = raw / k;
  const step = (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * k;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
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
    this.zoom = null;  // the pole map's zoomed box {re0, re1, im0, im1}, null: every pole
    this.attachZoom();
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
    // The box: every pole shown (Im symmetric), or the zoomed one (wheel; double-click: back).
    const reLo = Math.min(-1, ...all.map((p) => p[0])), reHi = Math.max(1, ...all.map((p) => p[0]));
    const imHi = Math.max(1, ...all.map((p) => Math.abs(p[1])));
    const pad = (reHi - reLo) * 0.05;
    const box = this.zoom ?? { re0: reLo - pad, re1: reHi + pad, im0: -imHi * 1.1, im1: imHi * 1.1 };
    const m = 40, sx = (W - 2 * m) / (box.re1 - box.re0), sy = (H - 2 * m) / (box.im1 - box.im0);
    const X = (re) => m + (re - box.re0) * sx, Y = (im) => H - m - (im - box.im0) * sy;
    this.box = { ...box, toData: (x, y) => [box.re0 + (x - m) / sx, box.im0 + (H - m - y) / sy] };
    // Axes through 0 where they are in view, ticks at round steps on the frame's edges.
    ctx.strokeStyle = "#bbb";
    ctx.beginPath();
    if (box.im0 <= 0 && box.im1 >= 0) { ctx.moveTo(m, Y(0)); ctx.lineTo(W - m, Y(0)); }
    if (box.re0 <= 0 && box.re1 >= 0) { ctx.moveTo(X(0), m); ctx.lineTo(X(0), H - m); }
    ctx.rect(m, m, W - 2 * m, H - 2 * m);
    ctx.stroke();
    ctx.fillStyle = "#555";
    ctx.font = "10px system-ui, sans-serif";
    const label = (v) => (Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-2 && v !== 0) ? v.toExponential(0) : String(Number(v.toPrecision(3))));
    this.ticks = { re: ticks(box.re0, box.re1), im: ticks(box.im0, box.im1) };
    ctx.strokeStyle = "#888";
    for (const v of this.ticks.re) {
      ctx.beginPath(); ctx.moveTo(X(v), H - m); ctx.lineTo(X(v), H - m + 4); ctx.stroke();
      ctx.fillText(label(v), X(v) - 8, H - m + 14);
    }
    for (const v of this.ticks.im) {
      ctx.beginPath(); ctx.moveTo(m - 4, Y(v)); ctx.lineTo(m, Y(v)); ctx.stroke();
      ctx.fillText(label(v), 2, Y(v) + 3);
    }
    ctx.fillText("Re [1/s]", W - m - 40, H - 4);
    ctx.fillText("Im [rad/s]", m + 2, m - 4);
    const inView = ([re, im]) => re >= box.re0 && re <= box.re1 && im >= box.im0 && im <= box.im1;
    for (const [re, im] of poles.filter(inView)) {
      const x = X(re), y = Y(im);
      ctx.strokeStyle = re > 0 ? "#e00000" : "#c04040";
      ctx.lineWidth = re > 0 ? 2.5 : 1;  // unstable: bold
      ctx.beginPath();
      ctx.moveTo(x - 4, y - 4); ctx.lineTo(x + 4, y + 4);
      ctx.moveTo(x - 4, y + 4); ctx.lineTo(x + 4, y - 4);
      ctx.stroke();
    }
    for (const [re, im] of closed.filter(inView)) {
      ctx.strokeStyle = re > 1e-9 ? "#e00000" : "#2060c0";
      ctx.lineWidth = re > 1e-9 ? 2.5 : 1;
      ctx.beginPath();
      ctx.arc(X(re), Y(im), 4, 0, 2 * Math.PI);
      ctx.stroke();
    }
    ctx.lineWidth = 1;
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillStyle = "#555";
    if (this.data) {
      ctx.fillText(`× open loop: ${poles.length} of ${this.data.poles.length} poles with |λ| ≤ ${radius} rad/s` +
        (poles.some(([re]) => re > 0) ? "; unstable ones (Re > 0) bold red" : ""), 6, 12);
    }
    if (this.closed.length) {
      ctx.fillStyle = "#2060c0";
      ctx.fillText(`○ closed loop: ${closed.length} of ${this.closed.length}` +
        (closed.some(([re]) => re > 1e-9) ? "; unstable ones (Re > 0) bold red" : ""), 6, 24);
    }
    if (this.zoom) {
      ctx.fillStyle = "#555";
      ctx.fillText("zoomed (double-click: all)", W - m - 130, 24);
    }
    return poles.length;
  }

  /** Wheel: zoom about the pointer (factor > 1 zooms out); double-click: every pole again. */
  attachZoom() {
    this.canvas.addEventListener("wheel", (ev) => {
      if (!this.box) return;
      ev.preventDefault();
      const r = this.canvas.getBoundingClientRect();
      const [re, im] = this.box.toData(ev.clientX - r.left, ev.clientY - r.top);
      this.zoomBy(Math.exp(ev.deltaY * 0.002), re, im);
    }, { passive: false });
    this.canvas.addEventListener("dblclick", () => { this.zoom = null; this.drawPoles(); });
  }

  /** Scales the box by `factor` about (re, im) [1/s, rad/s]. */
  zoomBy(factor, re, im) {
    const b = this.box;
    this.zoom = { re0: re + (b.re0 - re) * factor, re1: re + (b.re1 - re) * factor,
                  im0: im + (b.im0 - im) * factor, im1: im + (b.im1 - im) * factor };
    this.drawPoles();
  }

  /** The phase curves as drawn [deg], one per output. */
  phases() { return this.plots.length ? this.plots[1].data.slice(1) : []; }

  /** The chart canvases (for a PNG of the charts). */
  canvases() { return this.plots.map((p) => p.ctx.canvas); }
}
