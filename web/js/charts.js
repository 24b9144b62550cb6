// Live charts (uPlot) of every control-period sample: each chart keeps the last
// `window` seconds of rows (60 s: its history) in preallocated buffers, shows the
// last `span` seconds of them (setSpan) and redraws when rows came (at most once per
// animation frame). What is drawn is every sample, or, where a span holds more than
// DECIMATE_AT samples per pixel column, each column's min and max of every series
// (decimate(): the envelope a full-rate trace would paint, its peaks kept). Freeze
// stops the scrolling on a copy of the whole history, showing the span it had (zoom
// by dragging: re-decimated for the range; double-click shows all of it).
// Optional dashed limit lines (a torque's saturation) and a faint overlay (a held
// step response to compare with). The time charts share one cursor (uPlot's sync), and
// a zoom of one frozen chart zooms the others to the same time range.
import uPlot from "/node_modules/uplot/dist/uPlot.esm.js";
import { followWidth } from "./chart_width.js";

const timeSync = uPlot.sync("flexlab-time");
let zooming = false;  // (a zoom being passed on: not passed on again)
const DECIMATE_AT = 4;  // samples per pixel column beyond which a span is drawn as min/max

/**
 * The min/max envelope of columns [i0, i1) of data ([t, ...series], t ascending) in
 * `buckets` equal runs of rows: two points per run, at its first and last time, each
 * series' smaller and larger value in the order they occur (NaNs skipped; a run of
 * NaNs gives NaN, a gap). Returns arrays of 2·buckets values (fewer rows: a copy).
 */
export function decimate(data, i0, i1, buckets) {
  const rows = i1 - i0;
  if (rows <= 2 * buckets) return data.map((b) => b.slice(i0, i1));
  const out = data.map(() => new Float64Array(2 * buckets));
  const t = data[0];
  for (let k = 0; k < buckets; k++) {
    const a = i0 + Math.floor((k * rows) / buckets), b = i0 + Math.floor(((k + 1) * rows) / buckets);
    out[0][2 * k] = t[a];
    out[0][2 * k + 1] = t[b - 1];
    for (let s = 1; s < data.length; s++) {
      const v = data[s];
      let lo = Infinity, hi = -Infinity, ilo = -1, ihi = -1;
      for (let i = a; i < b; i++) {
        const x = v[i];
        if (x < lo) { lo = x; ilo = i; }
        if (x > hi) { hi = x; ihi = i; }
      }
      if (ilo < 0) { out[s][2 * k] = out[s][2 * k + 1] = NaN; continue; }
      const [first, second] = ilo <= ihi ? [lo, hi] : [hi, lo];
      out[s][2 * k] = first;
      out[s][2 * k + 1] = second;
    }
  }
  return out;
}

export class LiveChart {
  /**
   * el: container; series: [{label, column, scale (multiplier), stroke}] — or, instead of
   * a column, derive(layout) → ((telemetry, rowOffset) → value) or null when the layout
   * lacks what it needs; window [s]; Ts [s];
   * minSpan: the smallest y range shown (y units), so numerical noise about a
   * constant is drawn flat instead of magnified to full height.
   */
  constructor(el, title, series, window, Ts, yLabel, minSpan = 1e-6) {
    this.minSpan = minSpan;
    this.series = series;
    this.window = window;
    this.span = Math.min(10, window);  // [s] shown while scrolling (setSpan)
    this.frozenData = null;            // the history a frozen chart was frozen on
    this.allocate(Ts);
    this.version = 0;     // bumped by every change to draw
    this.drawn = -1;      // the version drawn last
    this.frozen = false;
    this.readers = null;
    this.limits = null;
    this.title = title;
    this.plot = new uPlot({
      title, width: el.clientWidth || 600, height: 180,
      scales: { x: { time: false, auto: () => !this.frozen }, y: { range: (u, min, max) => this.yRange(min, max) } },
      axes: [{ label: "t [s]" }, { label: yLabel }],
      series: [{ label: "t" }, ...series.map((s) => ({ label: s.label, stroke: s.stroke, width: 1.5 }))],
      cursor: { sync: { key: timeSync.key } },
      hooks: { draw: [(u) => this.drawLimits(u), (u) => this.drawOverlay(u)],
        setScale: [(u, key) => this.passZoom(u, key), (u, key) => this.redecimate(u, key)] },
    }, this.views(), el);
    this.plot.live = this;
    this.plot.over.addEventListener("dblclick", () => this.showAll());
    timeSync.sub(this.plot);
    followWidth(this.plot, el);
  }

  // A frozen chart's new time range (a drag zoom, a double-click reset) on every other frozen one.
  passZoom(u, key) {
    if (key !== "x" || !this.frozen || zooming) return;
    zooming = true;
    try {
      const { min, max } = u.scales.x;
      for (const p of timeSync.plots) if (p !== u && p.live?.frozen && p.root.offsetParent !== null) p.setScale("x", { min, max });
    } finally {
      zooming = false;
    }
  }

  // A frozen chart's new time range drawn from its history at the range's own resolution
  // (after uPlot's commit; the x scale does not follow the data while frozen, so the new
  // data keep the range, and the range's second setScale is recognised and ends here).
  redecimate(u, key) {
    if (key !== "x" || !this.frozen || !this.frozenData) return;
    const { min, max } = u.scales.x, range = `${min}|${max}`;
    if (range === this.decimatedRange) return;
    this.decimatedRange = range;
    const t = this.frozenData[0];
    const i0 = Math.max(0, lowerBound(t, min) - 1), i1 = Math.min(t.length, lowerBound(t, max) + 1);
    const data = decimate(this.frozenData, i0, i1, this.buckets());
    queueMicrotask(() => { if (this.frozen) u.setData(data); });
  }

  // A double-click on a frozen chart: all of its history (uPlot's own reset would show the
  // range's data, which are only the range).
  showAll() {
    const t = this.frozenData?.[0];
    if (this.frozen && t.length > 1) this.plot.setScale("x", { min: t[0], max: t[t.length - 1] });
  }

  // Pixel columns of the plotting area (at least 100).
  buckets() { return Math.max(100, Math.round(this.plot.bbox.width / (devicePixelRatio || 1))); }

  /** Shows the last `seconds` (≤ the history `window`) while scrolling. */
  setSpan(seconds) {
    this.span = Math.min(Math.max(seconds, this.Ts), this.window);
    if (this.frozen) {
      const t = this.frozenData[0];
      if (t.length > 1) this.plot.setScale("x", { min: Math.max(t[0], t[t.length - 1] - this.span), max: t[t.length - 1] });
    }
    this.version++;
  }

  /** Buffers for `window` seconds at period Ts (twice that: one copy per capacity rows). */
  allocate(Ts) {
    this.Ts = Ts;
    this.capacity = Math.ceil(this.window / Ts);
    this.buffers = [new Float64Array(2 * this.capacity), ...this.series.map(() => new Float64Array(2 * this.capacity))];
    this.n = 0;
  }

  /** Dashed horizontal lines at these values (y units), e.g. [−20, 20]; null: none. */
  setLimits(values) {
    this.limits = values && values.length ? values : null;
    this.version++;
  }

  /** Renames series i (0-based, the legend too) and reads it from another column. */
  setSeries(i, label, column, layout) {
    this.series[i].label = label;
    this.series[i].column = column;
    const el = this.plot.root.querySelectorAll(".u-legend .u-series .u-label")[i + 1];
    if (el) el.textContent = label;
    if (layout) this.setLayout(layout);
  }

  /**
   * Freezes (on a copy of the history, so zooming keeps working: the span shown, the
   * whole history after a double-click) or scrolls again.
   */
  freeze(on) {
    this.frozen = on;
    if (on) {
      const start = Math.max(0, this.n - this.capacity);
      this.frozenData = this.buffers.map((b) => b.slice(start, this.n));
      this.decimatedRange = "";
      this.plot.setData(decimate(this.frozenData, 0, this.n - start, this.buckets()));
      const t = this.frozenData[0];
      if (t.length > 1) this.plot.setScale("x", { min: Math.max(t[0], t[t.length - 1] - this.span), max: t[t.length - 1] });
    } else {
      this.frozenData = null;
      this.version++;
    }
  }

  /** Sets the title text (e.g. to say a column is absent). */
  setTitle(text) {
    const el = this.plot.root.querySelector(".u-title");
    if (el && el.textContent !== text) el.textContent = text;
  }

  // The data's range; a limit joins it once the data come within 4× of it
  // (a torque near saturation shows the line, one at rest keeps its detail).
  yRange(min, max) {
    if (!(min <= max)) return [-1, 1];
    let lo = min, hi = max;
    for (const v of this.limits ?? []) {
      if (Math.max(Math.abs(min), Math.abs(max)) > 0.25 * Math.abs(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
    if (hi - lo < this.minSpan) {
      const mid = (hi + lo) / 2;
      return [mid - this.minSpan / 2, mid + this.minSpan / 2];
    }
    const pad = (hi - lo) * 0.05;
    return [lo - pad, hi + pad];
  }

  drawLimits(u) {
    if (!this.limits) return;
    const { ctx, bbox } = u;
    ctx.save();
    ctx.strokeStyle = "#d04040";
    ctx.setLineDash([6, 4]);
    ctx.lineWidth = 1;
    for (const v of this.limits) {
      const y = u.valToPos(v, "y", true);
      if (y < bbox.top || y > bbox.top + bbox.height) continue;
      ctx.beginPath();
      ctx.moveTo(bbox.left, y);
      ctx.lineTo(bbox.left + bbox.width, y);
      ctx.stroke();
    }
    ctx.restore();
  }

  /**
   * A faint line under the live traces (a held step response, baseline.js): {t, y}
   * arrays in the chart's units, or null for none.
   */
  setOverlay(overlay) {
    this.overlay = overlay;
    this.version++;
  }

  drawOverlay(u) {
    const o = this.overlay;
    if (!o || o.t.length < 2) return;
    const { ctx, bbox } = u;
    ctx.save();
    ctx.beginPath();
    ctx.rect(bbox.left, bbox.top, bbox.width, bbox.height);
    ctx.clip();
    ctx.strokeStyle = "rgba(32, 96, 192, 0.3)";
    ctx.lineWidth = 4;
    ctx.beginPath();
    for (let i = 0; i < o.t.length; i++) {
      const x = u.valToPos(o.t[i], "x", true), y = u.valToPos(o.y[i], "y", true);
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    }
    ctx.stroke();
    ctx.restore();
  }

  /** Series i's samples (a copy) with t0 ≤ t < t1 among those kept: {t, y}. */
  samples(i, t0, t1) {
    const t = [], y = [];
    const start = Math.max(0, this.n - 2 * this.capacity);
    for (let k = start; k < this.n; k++) {
      const tk = this.buffers[0][k];
      if (tk >= t0 && tk < t1) { t.push(tk); y.push(this.buffers[i + 1][k]); }
    }
    return { t, y };
  }

  /** The latest change of series i (a reference): {t, from, to} or null. */
  lastChange(i) {
    const b = this.buffers[i + 1], tb = this.buffers[0];
    const to = b[this.n - 1];
    for (let k = this.n - 1; k > 0; k--) {
      if (b[k - 1] !== b[k]) {
        // the change's start: walk back over a ramp's period-by-period changes
        let s = k;
        while (s > 1 && b[s - 2] !== b[s - 1]) s--;
        return { t: tb[s], from: b[s - 1], to };
      }
    }
    return null;
  }

  /**
   * The layout columns this chart reads: its time, each series' column and what a derived
   * series `uses` (names, or a function of the layout giving them) — the frames'
   * subscription (docs/protocol.md §5 subscribe).
   */
  columns(layout) {
    const uses = (s) => (typeof s.uses === "function" ? s.uses(layout) : s.uses ?? []);
    return ["t", ...this.series.flatMap((s) => (s.derive ? uses(s) : [s.column]))];
  }

  /** True when every series' column is in the layout. */
  complete() { return Boolean(this.readers) && this.readers.every((f) => f !== null); }

  views() { return this.buffers.map((b) => b.subarray(0, this.n)); }

  /** Column indices for this layout. */
  setLayout(layout) {
    if (layout.Ts !== this.Ts) this.allocate(layout.Ts);  // a preset at another period: still `window` s
    // One reader per series: a column's value, or a value derived from the row.
    this.readers = this.series.map((s) => {
      if (s.derive) return s.derive(layout);
      const c = layout.columns.indexOf(s.column);
      return c < 0 ? null : (tel, o) => tel[o + c];
    });
    this.it = layout.columns.indexOf("t");
    this.n = 0;
    this.version++;
  }

  /** Appends every row of a frame. */
  push(frame) {
    if (!this.readers) return;
    for (let r = 0; r < frame.rows; r++) {
      if (this.n === 2 * this.capacity) {  // keep the newest `capacity`: one copy per capacity rows
        for (const b of this.buffers) b.copyWithin(0, this.capacity);
        this.n = this.capacity;
      }
      const o = r * frame.cols;
      this.buffers[0][this.n] = frame.telemetry[o + this.it];
      for (let i = 0; i < this.readers.length; i++) {
        const f = this.readers[i];
        this.buffers[i + 1][this.n] = f === null ? NaN : f(frame.telemetry, o) * (this.series[i].scale ?? 1);
      }
      this.n++;
    }
    if (frame.rows) this.version++;
  }

  /**
   * Redraws if rows came since the last draw (and not frozen): the last `span` seconds,
   * every sample, or their min/max per pixel column when that is more than DECIMATE_AT.
   */
  draw() {
    if (this.frozen || this.version === this.drawn) return;
    this.drawn = this.version;
    const start = Math.max(0, this.n - Math.min(this.capacity, Math.ceil(this.span / this.Ts)));
    const buckets = this.buckets();
    this.decimated = this.n - start > DECIMATE_AT * buckets;
    this.plot.setData(this.decimated ? decimate(this.buffers, start, this.n, buckets) : this.buffers.map((b) => b.subarray(start, this.n)));
  }
}

// The first index of the ascending array a with a[i] ≥ x (a.length if none).
function lowerBound(a, x) {
  let lo = 0, hi = a.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (a[mid] < x) lo = mid + 1; else hi = mid;
  }
  return lo;
}
