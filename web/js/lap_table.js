// Tracking figures of a live cable-robot session, lap after lap: one row per lap of the
// repeating path, newest first, from status.laps (docs/protocol.md; computed on the server
// by the code of `flexlab run`'s summary.tracking, hardware/experiment/tracking_report.h). Each row
// names the controller the lap ran with; a lap during which it was changed is "retuned".
import { controllerSummary, fmt, makeTable, reportRows } from "./step_table.js";

const um = (axis) => (l) => fmt(l[axis]?.rms_error * 1e6);

// [header, its full name (the header's title), cell]
const COLUMNS = [
  ["#", "lap number", (l) => String(l.index)],
  ["t [s]", "the lap's first and last period [s]", (l) => `${fmt(l.t_start_s, 4)}–${fmt(l.t_end_s, 4)}`],
  ["x RMS [µm]", "RMS tracking error in x over the lap [µm]", um("x")],
  ["y RMS [µm]", "RMS tracking error in y over the lap [µm]", um("y")],
  ["θ RMS [mrad]", "RMS tracking error in θ over the lap [mrad]", (l) => fmt(l.theta?.rms_error * 1e3)],
  ["T [N]", "commanded cable tensions, lowest … highest over the lap [N]", (l) => `${fmt(l.tension_min)}…${fmt(l.tension_max)}`],
  ["|τ| [N·m]", "peak |motor torque| over the lap [N·m]", (l) => fmt(l.peak_torque)],
];

export class LapTable {
  /// table: a <table> element; note: an element for what is being measured.
  constructor(table, note) {
    this.table = table;
    this.note = note;
    this.shown = "";
    makeTable(table, COLUMNS);
  }

  /// status: the session's status message (laps).
  show(status) {
    const laps = status.laps ?? [];
    this.note.textContent = laps.length ? "" : "Each lap of the repeating path is measured as it ends: its figures appear here.";
    const key = laps.length ? `${laps[laps.length - 1].index}/${laps.length}` : "";
    if (key === this.shown) return;
    this.shown = key;
    reportRows(this.table.tBodies[0], laps, COLUMNS,
      (l) => `${l.retuned ? "retuned during the lap · " : ""}${controllerSummary(l.controller)}`);
  }
}
