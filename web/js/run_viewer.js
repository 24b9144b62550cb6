// The run viewer (web/runs.html): the scripted runs of the server (GET /api/runs), any
// columns of any of their runs plotted with uPlot, several runs overlaid on one chart
// per column, each run's step report beside them. Data come from GET
// /api/runs/{id}/series (server/run_series.h): every row when they fit the chart's
// width, else the min/max envelope per pixel column, read again for a zoomed range —
// a run is never loaded whole into the page. An experiment's named plots (its thesis
// figure: summary.plots) can be drawn instead of the columns picked. ?run=<id> ticks that
// run's labels.
import uPlot from "/node_modules/uplot/dist/uPlot.esm.js";
import { fmt } from "./step_table.js";

const $ = (id) => document.getElementById(id);
const COLOURS = ["#2060c0", "#c04040", "#208040", "#a060c0", "#e09020", "#606060"];
const debug = (window.__runs = { runs: null, plotted: {}, error: "", draws: 0 });
const picked = new Map();  // "id/label" → {id, label, name, summary}
const charts = new Map();  // chart key (a column, or "<run id>#<plot>") → {plot, el, range, spec}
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

// The first picked run's named plots (its thesis figure: summary.plots, hardware/experiment/plot_layout.h).
function offerLayouts() {
  const first = [...picked.values()][0], plots = first?.summary?.plots ?? [];
  const now = $("runs-layout").value;
  $("runs-layout").replaceChildren(new Option("one chart per column picked", ""),
    ...plots.map((p, i) => new Option(`${first.name}: ${p.title}`, `${first.id}#${i}`)));
  $("runs-layout").value = [...$("runs-layout").options].some((o) => o.value === now) ? now : "";
}

// What to draw: a chart per picked column with every picked run on it, or the chosen
// run's named plots (each with its columns, scale, unit and runs).
function chartSpecs() {
  const runs = [...picked.values()];
  const layout = $("runs-layout").value;
  if (layout) {
    const [id, i] = layout.split("#"), owner = runs.find((r) => r.id === id), p = owner?.summary?.plots?.[Number(i)];
    if (p) {
      const labels = p.runs.length ? p.runs : owner.summary.runs.map((r) => r.run);
      const tauE = p.minus_equilibrium_torque ? owner.summary.equilibrium_torque?.[0] ?? 0 : 0;
      return [{ key: layout, title: p.title, unit: p.unit, columns: p.columns, minus: p.minus ?? "", scale: p.scale, offset: tauE,
        runs: labels.map((label) => ({ id, label })) }];
    }
  }
  return chosenColumns().map((c) => ({ key: c, title: c, unit: c, columns: [c], minus: "", scale: 1, offset: 0, runs }));
}

// The charts of chartSpecs(); the step reports below.
async function redraw() {
  showSteps();
  offerLayouts();
  const specs = picked.size ? chartSpecs() : [];
  for (const [k, ch] of charts) if (!specs.some((s) => s.key === k)) { ch.plot?.destroy(); ch.el.remove(); charts.delete(k); }
  if (!specs.length) { debug.plotted = {}; return; }
  for (const spec of specs) await drawChart(spec);  // one request at a time: GETs of /series share this client's compute slots
  debug.draws++;
}

// One chart over `range` ([t0, t1] s, or null: everything), each curve read decimated to its width.
async function drawChart(spec, range = charts.get(spec.key)?.range ?? null) {
  let ch = charts.get(spec.key);
  if (!ch) {
    const el = document.createElement("div");
    el.className = "run-chart";
    $("runs-charts").append(el);
    ch = { el, range: null, plot: null };
    charts.set(spec.key, ch);
  }
  ch.range = range;
  ch.spec = spec;
  const width = Math.max(400, Math.min(1400, ch.el.clientWidth || 900));
  const q = `&points=${2 * width}` + (range ? `&from=${range[0]}&to=${range[1]}` : "");
  const series = [];
  try {  // in turn: a client's compute jobs are served one at a time, at most 8 waiting (docs/security.md)
    for (const r of spec.runs) {
      series.push(await get(`/api/runs/${encodeURIComponent(r.id)}/series?run=${encodeURIComponent(r.label)}` +
        `&columns=${spec.columns.map(encodeURIComponent).join(",")}${spec.minus ? `&minus=${encodeURIComponent(spec.minus)}` : ""}${q}`));
    }
  } catch (e) {
    return say(`${spec.title}: ${e.message}`);
  }
  say("");
  const curves = spec.runs.flatMap((r, i) => spec.columns.map((c, k) => ({ name: `${r.id} ${r.label}${spec.columns.length > 1 || spec.minus ? ` ${c}${spec.minus ? ` − ${spec.minus}` : ""}` : ""}`,
    key: `${r.id}/${r.label}`, column: c, t: series[i].t, decimated: series[i].decimated, rows: series[i].rows,
    y: series[i].values[k].map((v) => (v === null ? null : v * spec.scale - spec.offset)) })));
  debug.plotted[spec.key] = Object.fromEntries(curves.map((c) => [spec.columns.length > 1 ? `${c.key} ${c.column}` : c.key,
    { t: c.t, y: c.y, decimated: c.decimated, rows: c.rows }]));
  // Runs of one experiment share their times; others are joined on t (uPlot.join, gaps between).
  const data = uPlot.join(curves.map((c) => [c.t, c.y]));
  const opts = {
    title: spec.title + (curves.some((c) => c.decimated) ? " (min/max per pixel column)" : ""),
    width, height: 260,
    scales: { x: { time: false } },
    axes: [{ label: "t [s]" }, { label: spec.unit }],
    series: [{ label: "t [s]" }, ...curves.map((c, i) => ({ label: c.name, stroke: COLOURS[i % COLOURS.length], width: 1.5, spanGaps: true }))],
    cursor: { drag: { x: true, y: false } },
    hooks: {
      setSelect: [(u) => {
        if (u.select.width < 5) return;
        const t0 = u.posToVal(u.select.left, "x"), t1 = u.posToVal(u.select.left + u.select.width, "x");
        u.setSelect({ width: 0, height: 0 }, false);
        redrawAll([t0, t1]);
      }],
    },
  };
  ch.plot?.destroy();
  ch.plot = new uPlot(opts, data, ch.el);
  ch.el.ondblclick = () => redrawAll(null);
}

// Every chart over one range (a zoom, or null: all of it), one after the other.
async function redrawAll(range) {
  for (const c of [...charts.values()]) await drawChart(c.spec, range);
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
$("runs-layout").addEventListener("change", () => redraw());
loadRuns().catch((e) => say(`runs: ${e.message}`));
setInterval(() => { if (!document.hidden) loadRuns().catch(() => {}); }, 3000);
