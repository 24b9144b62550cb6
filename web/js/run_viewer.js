// The run viewer (web/runs.html): the scripted runs of the server (GET /api/runs), any
// columns of any of their runs plotted with uPlot, several runs overlaid on one chart
// per column, each run's step report beside them. Data come from GET
// /api/runs/{id}/series (server/run_series.h): every row when they fit the chart's
// width, else the min/max envelope per pixel column, read again for a zoomed range —
// a run is never loaded whole into the page. ?run=<id> ticks that run's labels.
import uPlot from "/node_modules/uplot/dist/uPlot.esm.js";
import { fmt } from "./step_table.js";

const $ = (id) => document.getElementById(id);
const COLOURS = ["#2060c0", "#c04040", "#208040", "#a060c0", "#e09020", "#606060"];
const debug = (window.__runs = { runs: null, plotted: {}, error: "", draws: 0 });
const picked = new Map();  // "id/label" → {id, label, name, summary}
const charts = new Map();  // column → {plot, el, range}
const offered = new Set();  // run labels already listed as done

async function get(path) {
  const r = await fetch(path);
  const j = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(`${r.status}: ${j.field ? `${j.field}: ` : ""}${j.detail ?? r.statusText}`);
  return j;
}
function say(text) { $("runs-state").textContent = text; debug.error = text; }

async function loadRuns() {
  const runs = await get("/api/runs");
  debug.runs = runs;
  const wanted = new URLSearchParams(location.search).get("run");
  $("runs-empty").textContent = runs.length ? "" : "no scripted runs on this server yet: POST /api/runs (docs/clients.md)";
  $("runs-table").tBodies[0].replaceChildren(...runs.slice().reverse().map((r) => {
    const tr = document.createElement("tr");
    for (const v of [r.id, r.name, r.state + (r.error ? ` — ${r.error}` : "")]) tr.append(Object.assign(document.createElement("td"), { textContent: v }));
    const td = document.createElement("td");
    for (const label of r.state === "done" ? r.runs ?? [] : []) {
      const key = `${r.id}/${label}`, auto = r.id === wanted && !offered.has(key);
      offered.add(key);  // ?run= ticks a run's labels once, when it first shows done
      const box = Object.assign(document.createElement("input"), { type: "checkbox", checked: picked.has(key) || auto });
      box.setAttribute("aria-label", `plot ${r.id} ${label}`);
      box.addEventListener("change", () => pick(r, label, box.checked));
      const l = Object.assign(document.createElement("label"), { className: "run-label" });
      l.append(box, ` ${label}`);
      td.append(l, " ");
      if (auto) pick(r, label, true);
    }
    tr.append(td);
    return tr;
  }));
}

// Ticks or unticks one run label; the first tick fills the column menu from its CSV.
async function pick(r, label, on) {
  const key = `${r.id}/${label}`;
  if (!on) {
    picked.delete(key);
    return redraw();
  }
  const st = await get(`/api/runs/${encodeURIComponent(r.id)}`);
  picked.set(key, { id: r.id, label, name: r.name, summary: st.summary });
  if (!$("runs-columns").options.length) {
    const { columns } = await get(`/api/runs/${encodeURIComponent(r.id)}/columns?run=${encodeURIComponent(label)}`);
    const plotted = columns.filter((c) => c !== "t");
    const first = ["true.q", "y.q", "true.x"].find((c) => plotted.includes(c)) ?? plotted[0];
    $("runs-columns").replaceChildren(...plotted.map((c) => new Option(c, c, c === first, c === first)));
  }
  redraw();
}

function chosenColumns() { return [...$("runs-columns").selectedOptions].map((o) => o.value); }

// One chart per chosen column, every picked run on it; the step reports below.
async function redraw() {
  showSteps();
  const cols = chosenColumns();
  for (const [c, ch] of charts) if (!cols.includes(c) || !picked.size) { ch.plot.destroy(); ch.el.remove(); charts.delete(c); }
  if (!picked.size) { debug.plotted = {}; return; }
  await Promise.all(cols.map((c) => drawColumn(c)));
  debug.draws++;
}

// The column's chart over `range` ([t0, t1] s, or null: everything), read decimated to its width.
async function drawColumn(column, range = charts.get(column)?.range ?? null) {
  let ch = charts.get(column);
  if (!ch) {
    const el = document.createElement("div");
    el.className = "run-chart";
    $("runs-charts").append(el);
    ch = { el, range: null, plot: null };
    charts.set(column, ch);
  }
  ch.range = range;
  const width = Math.max(400, Math.min(1400, ch.el.clientWidth || 900));
  const q = `&points=${2 * width}` + (range ? `&from=${range[0]}&to=${range[1]}` : "");
  const runs = [...picked.values()];
  let series;
  try {
    series = await Promise.all(runs.map((r) => get(`/api/runs/${encodeURIComponent(r.id)}/series?run=${encodeURIComponent(r.label)}` +
      `&columns=${encodeURIComponent(column)}${q}`)));
  } catch (e) {
    return say(`${column}: ${e.message}`);
  }
  say("");
  debug.plotted[column] = Object.fromEntries(runs.map((r, i) => [`${r.id}/${r.label}`,
    { t: series[i].t, y: series[i].values[0], decimated: series[i].decimated, rows: series[i].rows }]));
  // Runs of one experiment share their times; others are joined on t (uPlot.join, gaps between).
  const data = uPlot.join(series.map((s) => [s.t, s.values[0]]));
  const opts = {
    title: column + (series.some((s) => s.decimated) ? " (min/max per pixel column)" : ""),
    width, height: 260,
    scales: { x: { time: false } },
    axes: [{ label: "t [s]" }, { label: column }],
    series: [{ label: "t [s]" }, ...runs.map((r, i) => ({ label: `${r.id} ${r.label}`, stroke: COLOURS[i % COLOURS.length], width: 1.5, spanGaps: true }))],
    cursor: { drag: { x: true, y: false } },
    hooks: {
      setSelect: [(u) => {
        if (u.select.width < 5) return;
        const t0 = u.posToVal(u.select.left, "x"), t1 = u.posToVal(u.select.left + u.select.width, "x");
        u.setSelect({ width: 0, height: 0 }, false);
        for (const c of charts.keys()) drawColumn(c, [t0, t1]);
      }],
    },
  };
  ch.plot?.destroy();
  ch.plot = new uPlot(opts, data, ch.el);
  ch.el.ondblclick = () => { for (const c of charts.keys()) drawColumn(c, null); };
}

function showSteps() {
  $("runs-steps").tBodies[0].replaceChildren(...[...picked.values()].map((r) => {
    const s = r.summary?.step?.[r.label];
    const tr = document.createElement("tr");
    const reached = (v) => (v < 0 ? "—" : fmt(v));  // −1: not reached (docs/protocol.md §3.3 steps)
    const cells = s ? [reached(s.rise_time_s), fmt(s.overshoot_percent), reached(s.settling_time_s), fmt(s.final_error_deg), fmt(s.peak_abs_torque)]
      : ["no step report", "", "", "", ""];
    for (const v of [`${r.id} ${r.label}`, ...cells]) tr.append(Object.assign(document.createElement("td"), { textContent: v }));
    return tr;
  }));
}

$("runs-columns").addEventListener("change", () => redraw());
loadRuns().catch((e) => say(`runs: ${e.message}`));
setInterval(() => { if (!document.hidden) loadRuns().catch(() => {}); }, 3000);
