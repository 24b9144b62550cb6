// Live charts (uPlot) of every control-period sample, not a decimated guess: each
// chart keeps the last `window` seconds of rows in preallocated buffers and
// redraws at the display rate. Freeze stops the scrolling (zoom by dragging).
import uPlot from "/node_modules/uplot/dist/uPlot.esm.js";

export class LiveChart {
  /**
   * el: container; series: [{label, column, scale (multiplier), stroke}]; window [s]; Ts [s].
   */
  constructor(el, title, series, window, Ts, yLabel) {
    this.series = series;
    this.capacity = Math.ceil(window / Ts);
    this.buffers = [new Float64Array(2 * this.capacity), ...series.map(() => new Float64Array(2 * this.capacity))];
    this.n = 0;
    this.frozen = false;
    this.columns = null;
    this.plot = new uPlot({
      title, width: el.clientWidth || 600, height: 180,
      scales: { x: { time: false } },
      axes: [{ label: "t [s]" }, { label: yLabel }],
      series: [{ label: "t" }, ...series.map((s) => ({ label: s.label, stroke: s.stroke, width: 1.5 }))],
    }, this.views(), el);
  }

  views() { return this.buffers.map((b) => b.subarray(0, this.n)); }

  /** Column indices for this layout. */
  setLayout(layout) {
    this.columns = this.series.map((s) => layout.columns.indexOf(s.column));
    this.it = layout.columns.indexOf("t");
    this.n = 0;
  }

  /** Appends every row of a frame. */
  push(frame) {
    if (!this.columns) return;
    for (let r = 0; r < frame.rows; r++) {
      if (this.n === 2 * this.capacity) {  // keep the newest `capacity`: one copy per capacity rows
        for (const b of this.buffers) b.copyWithin(0, this.capacity);
        this.n = this.capacity;
      }
      const o = r * frame.cols;
      this.buffers[0][this.n] = frame.telemetry[o + this.it];
      for (let i = 0; i < this.columns.length; i++) {
        const c = this.columns[i];
        this.buffers[i + 1][this.n] = c < 0 ? NaN : frame.telemetry[o + c] * (this.series[i].scale ?? 1);
      }
      this.n++;
    }
  }

  draw() {
    if (this.frozen) return;
    const start = Math.max(0, this.n - this.capacity);
    this.plot.setData(this.buffers.map((b) => b.subarray(start, this.n)));
  }
}
