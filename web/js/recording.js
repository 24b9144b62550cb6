// Records a window of telemetry in the page: every row of every frame (all the
// layout's columns, SI units as docs/protocol.md §3.2), from "record" until stop or
// until the window [s] is full, then exports it as CSV or JSON {columns, units,
// rows, lost, ...}. The CSV: "# key: value" lines of metadata (preset, run, session,
// start, Ts, the controller and plant overrides as JSON, rows lost), a header of
// column names, a line of their units (layout.units: the server's), then one row per
// control period — pandas reads it with read_csv(f, comment="#", header=[0, 1]). Rows are kept in
// Float64Array chunks, at most MAX_VALUES numbers (the window is shortened to fit
// and says so); rows the server could not deliver (a lag) are counted in `lost`;
// a new layout (reset, preset) ends the recording. Exports are Blobs built chunk
// by chunk (no one giant string).

const CHUNK_ROWS = 4096;
const MAX_VALUES = 16e6;  // 128 MB of samples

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
    this.units = (layout.units ?? []).slice();
    this.cols = this.columns.length;
    this.chunks = [];
    this.rows = 0;
    const wanted = Math.max(1, Math.round(seconds / layout.Ts));
    this.maxRows = Math.min(wanted, Math.floor(MAX_VALUES / this.cols));
    this.shortened = this.maxRows < wanted;
    this.meta = { ...meta, Ts: layout.Ts, epoch: layout.epoch, run: layout.run, preset: layout.preset, lost: 0 };
    this.active = true;
  }

  stop() { this.active = false; }

  /** Appends a frame's telemetry rows; stops itself when the window is full. */
  push(frame) {
    if (!this.active || frame.cols !== this.cols) return;
    this.meta.lost += frame.lost;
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

  // One string per chunk of rows, each row made by `line`.
  parts(line, sep) {
    const out = [];
    for (let c = 0; c * CHUNK_ROWS < this.rows; c++) {
      const lines = [];
      for (let i = c * CHUNK_ROWS; i < Math.min(this.rows, (c + 1) * CHUNK_ROWS); i++) lines.push(line(this.row(i)));
      out.push((c ? sep : "") + lines.join(sep));
    }
    return out;
  }

  csv() {
    const units = this.columns.map((_, i) => this.units[i] ?? "").join(",");
    return new Blob([metadataLines(this.meta), this.columns.join(",") + "\n", units + "\n", ...this.parts((r) => r.join(","), "\n"), "\n"], { type: "text/csv" });
  }

  json() {
    const head = JSON.stringify({ ...this.meta, columns: this.columns, units: this.units }).slice(0, -1);
    return new Blob([head, ',"rows":[', ...this.parts((r) => `[${Array.from(r, (v) => (Number.isFinite(v) ? String(v) : "null")).join(",")}]`, ","), "]}"], { type: "application/json" });
  }
}

/**
 * A CSV's metadata lines: "# key: value" per entry of meta (objects as JSON; empty
 * values left out), after one saying what the file is.
 */
export function metadataLines(meta) {
  const show = (v) => (v !== null && typeof v === "object" ? JSON.stringify(v) : String(v));
  return Object.entries({ recording: "FlexLab live session, SI units (the second header line)", ...meta })
    .filter(([, v]) => v !== undefined && v !== null && v !== "")
    .map(([k, v]) => `# ${k}: ${show(v).replace(/[\r\n]+/g, " ")}\n`).join("");
}

/** Offers a Blob as a file download. */
export function download(name, blob) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
