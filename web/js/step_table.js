// Step characteristics of the live session, as sisotool lists them: one row per reference
// step, newest first, from status.steps (docs/protocol.md; computed on the server by the
// code of `flexlab run`'s step report, hardware/experiment/step_report.h). Each row names the
// controller and the weights the step ran with.

export const fmt = (v, digits = 3) => (typeof v === "number" && Number.isFinite(v) ? Number(v.toPrecision(digits)).toString() : "—");
// A weight: 2e+5 rather than 200000.
const weight = (v) => (v !== 0 && (Math.abs(v) >= 1e4 || Math.abs(v) < 1e-3) ? v.toExponential(2).replace(/\.?0+e/, "e") : fmt(v));

// "lqr: u 1e7, du 1, q 2e5, dq 10; R 1" — the spec's weights and scalar gains, briefly.
export function controllerSummary(spec) {
  if (!spec || typeof spec !== "object") return "—";
  const parts = [];
  const scalars = (obj) => Object.entries(obj).filter(([k, v]) => typeof v === "number" && k !== "torque_limit")
    .map(([k, v]) => `${k} ${weight(v)}`);
  if (spec.weights && typeof spec.weights === "object") parts.push(scalars(spec.weights).join(", "));
  const top = scalars(spec);
  // arrays of numbers (the cable LQR's Q and L) by their first entry; the tension method
  for (const [k, v] of Object.entries(spec))
    if (Array.isArray(v) && v.length && v.every((x) => typeof x === "number")) top.push(`${k} ${weight(v[0])}${v.length > 1 ? "…" : ""}`);
  if (typeof spec.tension?.method === "string") top.push(`tension ${spec.tension.method.replace(/_/g, " ")}`);
  if (top.length) parts.push(top.join(", "));
  return `${spec.type ?? "?"}${parts.length ? ": " + parts.filter(Boolean).join("; ") : ""}`;
}

// [header, its full name (the header's title), cell]
const COLUMNS = [
  ["#", "step number", (s) => String(s.index)],
  ["step [°]", "the reference before → after [°]", (s) => `${fmt(s.from_deg, 4)}→${fmt(s.to_deg, 4)}`],
  ["rise [s]", "rise time, 10–90 % of the step [s]", (s) => (s.rise_time_s < 0 ? "not reached" : fmt(s.rise_time_s))],
  ["OS [%]", "overshoot [% of the step]", (s) => fmt(s.overshoot_percent)],
  ["settle [s]", "settling time into ±2 % of the step [s]", (s) => (s.settling_time_s < 0 ? "not settled" : fmt(s.settling_time_s))],
  ["e∞ [°]", "steady-state error at the record's end [°]", (s) => fmt(s.final_error_deg, 2)],
  ["|τ| [N·m]", "peak |motor torque| [N·m]", (s) => fmt(s.peak_abs_torque)],
  ["u25 [mm]", "largest tip deflection u25 after the step [mm]",
    (s) => fmt(s.vibration?.u25 ? s.vibration.u25.peak_m_or_rad * 1e3 : NaN)],
];

// A table's header row from [header, its full name (title), cell] columns, and its body.
export function makeTable(table, columns) {
  const head = table.createTHead().insertRow();
  for (const [header, title] of columns) {
    const th = document.createElement("th");
    th.scope = "col";
    th.textContent = header;
    th.title = title;
    head.appendChild(th);
  }
  table.createTBody();
}

// Two rows per report, newest first: its figures (data-index), then a label row across
// the columns (returned cells: the caller fills them).
export function reportRows(body, reports, columns, label) {
  body.replaceChildren();
  return [...reports].reverse().map((r) => {
    const row = body.insertRow();
    row.dataset.index = String(r.index);
    for (const [, , cell] of columns) row.insertCell().textContent = cell(r);
    const under = body.insertRow();
    under.className = "step-label";
    const cell = under.insertCell();
    cell.colSpan = columns.length;
    cell.textContent = label(r);
    return [r, cell];
  });
}

export class StepTable {
  /// table: a <table> element; note: an element for "measuring since …"; baseline: the
  /// Baseline whose held step a row's "hold" button sets (null: no buttons).
  constructor(table, note, baseline = null) {
    this.table = table;
    this.note = note;
    this.baseline = baseline;
    this.shown = "";
    makeTable(table, COLUMNS);
  }

  /// status: the session's status message (steps, step_recording_since).
  show(status) {
    this.baseline?.capture(status.steps);
    const since = status.step_recording_since;
    this.note.textContent = typeof since === "number"
      ? `measuring the step from t = ${since.toFixed(3)} s (complete at the next step or after 5 s)…`
      : (status.steps?.length ? "" : "Change the reference (e.g. +5°): each step's characteristics appear here.");
    const steps = status.steps ?? [];
    const key = steps.length ? `${steps[steps.length - 1].index}/${steps.length}` : "";
    if (key === this.shown) return;
    this.shown = key;
    const body = this.table.tBodies[0];
    const rows = reportRows(body, steps, COLUMNS, (s) => `t = ${fmt(s.t_step_s, 5)} s · ${controllerSummary(s.controller)}`);
    for (const [s, cell] of rows) {
      if (this.baseline?.has(s.index)) {  // hold this response under the next steps
        const b = document.createElement("button");
        b.className = "hold";
        b.textContent = "hold";
        b.title = "draw this response faintly under the next steps, scaled to their size";
        b.setAttribute("aria-label", `hold step ${s.index} as the baseline`);
        b.setAttribute("aria-pressed", String(this.baseline.held === s.index));
        b.addEventListener("click", () => {
          const held = this.baseline.hold(s.index);
          for (const other of body.querySelectorAll("button.hold"))
            other.setAttribute("aria-pressed", String(other === b && held === s.index));
        });
        cell.append(" ", b);
      }
    }
  }
}
