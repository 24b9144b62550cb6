// Records a window of telemetry in the page: every row of every frame (all the
// layout's columns, SI units as docs/protocol.md §4), from "record" until stop or
// until the window [s] is full, then exports it as CSV (a header of column names,
// one row per control period) or JSON {columns, rows, ...}. Rows are kept in
// Float64Array chunks; a new layout (reset, preset) ends the recording.

const CHUNK_ROWS = 4096;

export class Recording {
  constructor() {
    this.active = false;
    this.columns = [];
    this.chunks = [];
    this.rows = 0;
    this.maxRows = 0;
    this.meta = {};
  }

  /** Starts a recording of at most `seconds` of samples of a layout (Ts [s]). */
  start(layout, seconds, meta = {}) {
    this.columns = layout.columns.slice();
    this.cols = this.columns.length;
    this.chunks = [];
    this.rows = 0;
    this.maxRows = Math.max(1, Math.round(seconds / layout.Ts));
    this.meta = { ...meta, Ts: layout.Ts, epoch: layout.epoch, run: layout.run, preset: layout.preset };
    this.active = true;
  }

  stop() { this.active = false; }

  /** Appends a frame's telemetry rows; stops itself when the window is full. */
  push(frame) {
    if (!this.active || frame.cols !== this.cols) return;
    for (let r = 0; r < frame.rows && this.rows < this.maxRows; r++) {
      const k = this.rows % CHUNK_ROWS;
      if (k === 0) this.chunks.push(new Float64Array(CHUNK_ROWS * this.cols));
      this.chunks[this.chunks.length - 1].set(frame.telemetry.subarray(r * frame.cols, (r + 1) * frame.cols), k * this.cols);
      this.rows++;
    }
    if (this.rows >= this.maxRows) this.active = false;
  }

  /** Seconds recorded so far. */
  seconds() { return this.rows * (this.meta.Ts ?? 0); }

  row(i) {
    const c = this.chunks[Math.floor(i / CHUNK_ROWS)], o = (i % CHUNK_ROWS) * this.cols;
    return c.subarray(o, o + this.cols);
  }

  csv() {
    const lines = [this.columns.join(",")];
    for (let i = 0; i < this.rows; i++) lines.push(Array.from(this.row(i), (v) => String(v)).join(","));
    return lines.join("\n") + "\n";
  }

  json() {
    const rows = [];
    for (let i = 0; i < this.rows; i++) rows.push(Array.from(this.row(i)));
    return JSON.stringify({ ...this.meta, columns: this.columns, rows, units: "SI: m, rad, s, N, N·m" });
  }
}

/** Offers text as a file download. */
export function download(name, text, type) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
