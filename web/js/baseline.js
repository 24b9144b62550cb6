// Compare designs: a step response held as a baseline, drawn faintly on the joint-angle
// chart under the live trace — aligned to the chart's latest reference step and scaled
// to its size, as sisotool overlays designs:
//   y(t) = from + (to − from)·(q_b(τ) − from_b)/(to_b − from_b),   τ = t − t_step,
// with q_b the held step's response (captured from the chart's own samples when its
// report arrives: status.steps) and from/to/t_step the latest change of the reference.

const MAX_TRACES = 20;

export class Baseline {
  /** chart: the joint-angle LiveChart; series q and the reference (0-based). */
  constructor(chart, qSeries = 0, refSeries = 1) {
    this.chart = chart;
    this.q = qSeries;
    this.ref = refSeries;
    this.traces = new Map();  // step index → {tau [s], norm (0 → 1)}
    this.held = null;
    this.key = "";
    this.points = 0;
  }

  /** status.steps: the response of each new step, from the chart while it still has it. */
  capture(steps) {
    for (const s of steps ?? []) {
      if (this.traces.has(s.index) || s.to_deg === s.from_deg) continue;
      const { t, y } = this.chart.samples(this.q, s.t_step_s - 1e-9, s.t_step_s + s.duration_s + 1e-9);
      if (t.length < 10) continue;  // (the chart no longer has it)
      const span = s.to_deg - s.from_deg;
      this.traces.set(s.index, { tau: t.map((x) => x - s.t_step_s), norm: y.map((v) => (v - s.from_deg) / span) });
    }
    for (const k of [...this.traces.keys()].sort((a, b) => a - b).slice(0, Math.max(0, this.traces.size - MAX_TRACES))) {
      if (k !== this.held) this.traces.delete(k);
    }
  }

  has(index) { return this.traces.has(index); }

  /** Holds step `index` as the baseline (again: releases it); returns the held index or null. */
  hold(index) {
    this.held = this.held === index || !this.traces.has(index) ? null : index;
    this.key = "";
    this.update();
    return this.held;
  }

  /** Each frame: the held response at the chart's latest reference step (or none). */
  update() {
    const c = this.held === null ? null : this.chart.lastChange(this.ref);
    const key = c && c.to !== c.from ? `${this.held}:${c.t}:${c.from}:${c.to}` : "";
    if (key === this.key) return;
    this.key = key;
    if (!key) {
      this.points = 0;
      this.chart.setOverlay(null);
      return;
    }
    const tr = this.traces.get(this.held);
    this.points = tr.tau.length;
    this.chart.setOverlay({ t: tr.tau.map((x) => c.t + x), y: tr.norm.map((v) => c.from + (c.to - c.from) * v) });
  }
}
