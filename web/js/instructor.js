// The instructor view (web/instructor.html): every live session of the server with its
// controller, its newest step's or lap's figures and its lab progress, refreshed every
// 2 s from GET /api/class; each openable read-only (the dashboard's ?watch=<id>); the
// class's results as CSV (GET /api/class.csv). Both routes need the instructor token
// (server/class_report.h, docs/protocol.md), sent as "Authorization: Bearer <token>";
// the page keeps it in sessionStorage (this tab only).
import { controllerSummary, fmt } from "./step_table.js";

const $ = (id) => document.getElementById(id);
const debug = (window.__flexlab = { polls: 0, sessions: null, error: "" });
let token = sessionStorage.getItem("flexlab-instructor") ?? "";
let timer = null;

async function get(path) {
  const r = await fetch(path, { headers: { Authorization: `Bearer ${token}` } });
  if (!r.ok) {
    const e = await r.json().catch(() => ({}));
    throw new Error(`${r.status}: ${e.detail ?? r.statusText}`);
  }
  return r;
}

// "90→95°: rise 0.098 s, OS 4.6 %, settle 0.271 s" or "lap 3: x 9.6 µm, y 7.2 µm RMS"
function lastFigures(s) {
  const st = s.last_step, lp = s.last_lap;
  if (lp)  // a cable robot: its laps (it has no steps)
    return `lap ${lp.index}: x ${fmt(lp.x?.rms_error * 1e6)} µm, y ${fmt(lp.y?.rms_error * 1e6)} µm RMS, T ${fmt(lp.tension_min)}…${fmt(lp.tension_max)} N`;
  if (!st) return "no step yet";
  return `step ${st.index}, ${fmt(st.from_deg, 4)}→${fmt(st.to_deg, 4)}°: rise ${st.rise_time_s < 0 ? "—" : fmt(st.rise_time_s)} s, ` +
    `OS ${fmt(st.overshoot_percent)} %, settle ${st.settling_time_s < 0 ? "not settled" : `${fmt(st.settling_time_s)} s`}, |τ| ${fmt(st.peak_abs_torque)} N·m`;
}

function labText(lab) {
  if (!lab) return "—";
  const ticks = lab.tasks.map((t) => `${t.met ? "✓" : "○"} ${t.id}`).join(" ");
  return `${lab.name}: ${lab.met}/${lab.of} (${ticks})`;
}

function show(sessions) {
  debug.sessions = sessions;
  const body = $("class-table").tBodies[0];
  body.replaceChildren(...sessions.map((s) => {
    const row = document.createElement("tr");
    row.dataset.session = s.id;
    const cells = [s.id, s.preset || "—", `${s.state}, t = ${fmt(s.t, 4)} s${s.clients ? ` · ${s.clients} watching` : ""}`,
      controllerSummary(s.controller), lastFigures(s), labText(s.lab)];
    for (const c of cells) row.insertCell().textContent = c;
    const a = Object.assign(document.createElement("a"), { href: s.watch, target: "_blank", rel: "noopener", textContent: "watch" });
    a.setAttribute("aria-label", `watch session ${s.id} (read-only)`);
    row.insertCell().append(a);
    return row;
  }));
  $("class-empty").textContent = sessions.length ? "" : "No live session on this server yet.";
}

async function poll() {
  try {
    show(await (await get("/api/class")).json());
    debug.polls++;
    debug.error = "";
    $("class-state").textContent = `${debug.sessions.length} session${debug.sessions.length === 1 ? "" : "s"} · updated ${new Date().toLocaleTimeString()}`;
    $("class-state").className = "reply ok";
    $("class-csv").disabled = false;
  } catch (e) {
    debug.error = e.message;
    $("class-state").textContent = e.message;
    $("class-state").className = "reply error";
    $("class-csv").disabled = true;
  }
}

function begin() {
  clearInterval(timer);
  poll();
  timer = setInterval(poll, 2000);
}

$("class-login").addEventListener("submit", (e) => {
  e.preventDefault();
  token = $("class-token").value.trim();
  sessionStorage.setItem("flexlab-instructor", token);
  begin();
});
$("class-csv").addEventListener("click", async () => {
  try {
    const blob = await (await get("/api/class.csv")).blob();
    const a = Object.assign(document.createElement("a"), { href: URL.createObjectURL(blob),
      download: `flexlab-class-results-${new Date().toISOString().slice(0, 19).replace(/:/g, "")}.csv` });
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  } catch (e) {
    $("class-state").textContent = e.message;
    $("class-state").className = "reply error";
  }
});
if (token) {
  $("class-token").value = token;
  begin();
}
