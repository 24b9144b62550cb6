// The sweep viewer (web/sweeps.html): the server's sweeps (GET /api/sweeps, server/
// sweep_store.h), one sweep's table (GET /api/sweeps/{id}?format=csv: one row per point,
// `id`, the axes, the figures, `error`; the status names which columns are axes and
// which figures) and a chosen figure over one axis (uPlot: a line per combination of
// the other axes) or two (a heat map on a canvas, cells coloured by value, grey where
// the point has no value). ?sweep=<id> opens that sweep.
import uPlot from "/node_modules/uplot/dist/uPlot.esm.js";

const $ = (id) => document.getElementById(id);
const COLOURS = ["#2060c0", "#c04040", "#208040", "#a060c0", "#e09020", "#606060", "#20a0a0", "#c08060"];
const debug = (window.__sweeps = { list: null, open: null, rows: null, cells: null, lines: null, error: "" });
let open = null;  // {status, columns, rows}
let chart = null;

async function get(path, text = false) {
  const r = await fetch(path);
  if (!r.ok) {
    const j = await r.json().catch(() => ({}));
    throw new Error(`${r.status}: ${j.field ? `${j.field}: ` : ""}${j.detail ?? r.statusText}`);
  }
  return text ? r.text() : r.json();
}
function say(text) { $("sweeps-state").textContent = text; debug.error = text; }

// RFC 4180 as the server writes it (sweep.h: quotes only around commas and quotes).
function parseCsv(text) {
  const rows = [];
  for (const line of text.split("\n")) {
    if (!line) continue;
    const cells = [];
    for (let i = 0; i <= line.length;) {
      if (line[i] === "\"") {
        let v = "", j = i + 1;
        for (; j < line.length; j++) {
          if (line[j] === "\"" && line[j + 1] === "\"") { v += "\""; j++; } else if (line[j] === "\"") break; else v += line[j];
        }
        cells.push(v);
        i = j + 2;
      } else {
        const j = line.indexOf(",", i);
        cells.push(line.slice(i, j < 0 ? line.length : j));
        i = j < 0 ? line.length + 1 : j + 1;
      }
    }
    rows.push(cells);
  }
  return rows;
}
const num = (s) => (s === "" || s === undefined ? NaN : Number(s));

async function loadList() {
  const list = await get("/api/sweeps");
  debug.list = list;
  $("sweeps-empty").textContent = list.length ? "" : "no sweeps on this server yet: POST /api/sweeps with a manifest of config/sweeps/ (docs/deploy.md)";
  $("sweeps-table").tBodies[0].replaceChildren(...list.slice().reverse().map((s) => {
    const tr = document.createElement("tr");
    for (const v of [s.id, s.name, s.state + (s.error ? ` — ${s.error}` : ""), `${s.done} / ${s.points}${s.failed ? ` (${s.failed} failed)` : ""}`]) {
      tr.append(Object.assign(document.createElement("td"), { textContent: v }));
    }
    const b = Object.assign(document.createElement("button"), { textContent: "open" });
    b.setAttribute("aria-label", `open sweep ${s.id}`);
    b.addEventListener("click", () => openSweep(s.id).catch((e) => say(e.message)));
    const td = document.createElement("td");
    td.append(b);
    tr.append(td);
    return tr;
  }));
  return list;
}

async function openSweep(id) {
  const status = await get(`/api/sweeps/${encodeURIComponent(id)}`);
  const table = parseCsv(await get(`/api/sweeps/${encodeURIComponent(id)}?format=csv`, true));
  open = { status, columns: table[0] ?? [], rows: table.slice(1) };
  debug.open = status;
  debug.rows = open.rows;
  say(`${status.id} (${status.name}): ${status.state}, ${status.done} / ${status.points} points`);
  const opts = (sel, names, none) => sel.replaceChildren(...(none ? [Object.assign(new Option("— none", ""), {})] : []), ...names.map((n) => new Option(n, n)));
  opts($("sweep-figure"), status.collect, false);
  opts($("sweep-x"), status.axes, false);
  opts($("sweep-y"), status.axes, true);
  if (status.axes.length > 1) $("sweep-y").value = status.axes[1];
  const thead = document.createElement("tr");
  for (const c of open.columns) thead.append(Object.assign(document.createElement("th"), { scope: "col", textContent: c }));
  $("sweep-rows").tHead.replaceChildren(thead);
  $("sweep-rows").tBodies[0].replaceChildren(...open.rows.map((r) => {
    const tr = document.createElement("tr");
    r.forEach((v, k) => tr.append(Object.assign(document.createElement("td"), {
      textContent: k > 0 && k < r.length - 1 && v !== "" && Number.isFinite(Number(v)) ? String(+Number(v).toPrecision(6)) : v })));
    return tr;
  }));
  draw();
}

// Viridis-like: five stops, interpolated.
const RAMP = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function colour(f) {
  const x = Math.min(1, Math.max(0, f)) * (RAMP.length - 1), i = Math.min(RAMP.length - 2, Math.floor(x)), t = x - i;
  const c = RAMP[i].map((v, k) => Math.round(v + t * (RAMP[i + 1][k] - v)));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

function draw() {
  if (!open) return;
  chart?.destroy();
  chart = null;
  $("sweep-plot").replaceChildren();
  const col = (name) => open.columns.indexOf(name);
  const fig = $("sweep-figure").value, xa = $("sweep-x").value, ya = $("sweep-y").value;
  if (!fig || !xa) return;
  const fi = col(fig), xi = col(xa), yi = ya && ya !== xa ? col(ya) : -1;
  const xs = [...new Set(open.rows.map((r) => num(r[xi])))].sort((a, b) => a - b);
  if (yi >= 0) {  // a heat map
    const ys = [...new Set(open.rows.map((r) => num(r[yi])))].sort((a, b) => a - b);
    const cells = open.rows.map((r) => ({ x: num(r[xi]), y: num(r[yi]), value: num(r[fi]), id: r[0] }));
    const finite = cells.map((c) => c.value).filter(Number.isFinite);
    const lo = Math.min(...finite), hi = Math.max(...finite);
    const W = Math.min(900, $("sweep-plot").clientWidth || 900), H = 420, L = 80, B = 40, T = 10, R = 10;
    const cw = (W - L - R) / xs.length, ch = (H - T - B) / ys.length;
    const c = Object.assign(document.createElement("canvas"), { width: W, height: H });
    c.setAttribute("role", "img");
    c.setAttribute("aria-label", `${fig} over ${xa} and ${ya}: a heat map, ${finite.length} of ${cells.length} points with a value`);
    const g = c.getContext("2d");
    g.font = "12px sans-serif";
    for (const cell of cells) {
      const i = xs.indexOf(cell.x), j = ys.indexOf(cell.y);
      g.fillStyle = Number.isFinite(cell.value) ? colour(hi > lo ? (cell.value - lo) / (hi - lo) : 0.5) : "#bbb";
      g.fillRect(L + i * cw, T + (ys.length - 1 - j) * ch, cw - 1, ch - 1);
    }
    g.fillStyle = "#222";
    xs.forEach((x, i) => g.fillText(String(+x.toPrecision(4)), L + i * cw + 2, H - B + 15));
    ys.forEach((y, j) => g.fillText(String(+y.toPrecision(4)), 4, T + (ys.length - 1 - j) * ch + ch / 2 + 4));
    g.fillText(xa, L + (W - L) / 2 - 20, H - 6);
    g.fillText(ya, 4, 12);
    c.title = "hover a cell for its value";
    c.addEventListener("mousemove", (ev) => {
      const rect = c.getBoundingClientRect(), i = Math.floor((ev.clientX - rect.left - L) / cw), j = ys.length - 1 - Math.floor((ev.clientY - rect.top - T) / ch);
      const cell = cells.find((k) => k.x === xs[i] && k.y === ys[j]);
      c.title = cell ? `${cell.id}: ${xa} ${cell.x}, ${ya} ${cell.y}: ${fig} ${Number.isFinite(cell.value) ? cell.value.toPrecision(6) : "no value"}` : "";
    });
    $("sweep-plot").append(c);
    $("sweep-legend").textContent = `${fig}: ${lo.toPrecision(4)} (dark) … ${hi.toPrecision(4)} (yellow); grey: no value`;
    debug.cells = cells;
    debug.lines = null;
    return;
  }
  // One axis: a line per combination of the other axes (at most 8 drawn).
  const others = open.status.axes.filter((a) => a !== xa).map(col);
  const groups = new Map();
  for (const r of open.rows) {
    const key = others.map((k) => `${open.columns[k]} ${r[k]}`).join(", ") || fig;
    if (!groups.has(key)) groups.set(key, new Map());
    groups.get(key).set(num(r[xi]), num(r[fi]));
  }
  const lines = [...groups.entries()].slice(0, 8);
  const data = [xs, ...lines.map(([, m]) => xs.map((x) => (m.has(x) && Number.isFinite(m.get(x)) ? m.get(x) : null)))];
  chart = new uPlot({
    width: Math.min(900, $("sweep-plot").clientWidth || 900), height: 360, title: `${fig} over ${xa}`,
    scales: { x: { time: false } }, axes: [{ label: xa }, { label: fig }],
    series: [{ label: xa }, ...lines.map(([k], n) => ({ label: k, stroke: COLOURS[n % COLOURS.length], points: { show: true } }))],
  }, data, $("sweep-plot"));
  $("sweep-legend").textContent = groups.size > 8 ? `the first 8 of ${groups.size} combinations of the other axes` : "";
  debug.lines = { xs, series: lines.map(([k, m]) => ({ key: k, values: xs.map((x) => m.get(x)) })) };
  debug.cells = null;
}

for (const id of ["sweep-figure", "sweep-x", "sweep-y"]) $(id).addEventListener("change", draw);
loadList()
  .then((list) => {
    const wanted = new URLSearchParams(location.search).get("sweep");
    if (wanted && list.some((s) => s.id === wanted)) return openSweep(wanted);
    return null;
  })
  .catch((e) => say(e.message));
