// The rig panel: what docs/protocol.md says of hardware sessions (§1 GET /api/rig,
// POST /api/sessions {"hardware": true}, POST /api/sessions/{id}/estop; §3.3
// status.rig and status.timing; §5 arm, disarm, estop, clear_fault). Shown only
// when the server drives a rig (`flexlab serve --rig udp://…`). "Run on the rig"
// starts a hardware session of the chosen preset; on one, the rig's state
// (disarmed, ARMED, E-STOPPED, faulted and why), a watchdog trip in large type,
// Arm / Disarm / Clear fault / reset, the rig's packet counters and the session
// clock's timing. The E-STOP is a big button always on screen: the estop command
// on the session's WebSocket (watchers may send it), or POST …/estop when the
// WebSocket is not open or does not answer within 0.5 s.
import { createSession, estopSession, rigInfo } from "./protocol.js";

const BIT = { estop: 2, watchdog: 4, fault: 8 };  // status.rig.rig_status: 1 armed, 2 e-stop, 4 watchdog, 8 fault, 16 saturated
const ESTOP_ACK_S = 0.5;
const DEFAULT_PRESET = "rig_lshape_lqr";

const us = (s) => `${Math.round(s * 1e6)}`;
const age = (s) => (s < 1e-3 ? `${Math.round(s * 1e6)} µs` : s < 1 ? `${(s * 1e3).toFixed(1)} ms` : `${s.toFixed(1)} s`);

/**
 * One line of a status.timing (§3.3): periods, wake-ups (when a simulated session runs
 * several periods per wake-up), overruns, jitter p50/p99/max and compute p99 in µs.
 */
export function timingText(t) {
  if (!t) return "";
  const wakeups = t.wakeups !== undefined && t.wakeups !== t.periods ? ` · ${t.wakeups} wake-ups` : "";
  return `${t.periods} periods${wakeups} · ${t.overruns} overruns · jitter p50 ${us(t.jitter_p50_s)} / p99 ${us(t.jitter_p99_s)} / ` +
    `max ${us(t.jitter_max_s)} µs · compute p99 ${us(t.compute_p99_s)} µs`;
}

/**
 * A hardware session's state as the panel names it (status.rig non-null): E-STOPPED
 * (latched here or on the rig), faulted (the run, our rig connection or the rig), ARMED, disarmed.
 */
export function rigState(status) {
  const r = status.rig;
  if (r.estopped || r.rig_status & BIT.estop) return "E-STOPPED";
  if (r.faulted || status.state === "faulted" || r.rig_status & BIT.fault) return "faulted";
  return r.armed ? "ARMED" : "disarmed";
}

/** Why a watchdog tripped, or null: ours ("rig.watchdog: …" in the error) or the rig's (its status bit 2). */
export function watchdogText(status) {
  const text = [status.error, status.rig?.fault].find((e) => e && e.includes("rig.watchdog"));
  if (text) return `WATCHDOG: ${text}`;
  if (status.rig && status.rig.rig_status & BIT.watchdog) return "WATCHDOG: the rig's own watchdog tripped (no command in time): motors off";
  return null;
}

// The counters shown: [label, (status) → text].
const COUNTERS = [
  ["packets accepted", (s) => s.rig.sensor_accepted],
  ["lost", (s) => s.rig.lost],
  ["refused (replay + window + MAC + other)", (s) =>
    `${s.rig.refused_replay + s.rig.refused_window + s.rig.refused_mac + s.rig.refused_other} ` +
    `(${s.rig.refused_replay} + ${s.rig.refused_window} + ${s.rig.refused_mac} + ${s.rig.refused_other})`],
  ["repeats (no new packet)", (s) => s.rig.repeats],
  ["commands sent", (s) => s.rig.commands_sent],
  ["last packet age", (s) => age(s.rig.last_age_s)],
  ["periods · overruns", (s) => `${s.timing.periods} · ${s.timing.overruns}`],
  ["jitter p50 / p99 / max [µs]", (s) => `${us(s.timing.jitter_p50_s)} / ${us(s.timing.jitter_p99_s)} / ${us(s.timing.jitter_max_s)}`],
  ["compute p99 [µs]", (s) => us(s.timing.compute_p99_s)],
];

export class RigPanel {
  /**
   * root: the panel (index.html #rig); estop: the E-STOP button; hooks:
   * send(cmd) → Promise (the session's WebSocket: the ack's result, or rejects);
   * onSession(created) — a hardware session was created (the POST's answer): switch to it.
   */
  constructor(root, estop, hooks) {
    this.root = root;
    this.estopButton = estop;
    this.hooks = hooks;
    this.url = null;
    this.sessionId = "";
    this.hardware = false;
    this.last = null;  // the newest status of this session (WebSocket or GET)
    const q = (sel) => root.querySelector(sel);
    this.el = {
      url: q(".rig-url"), use: q(".rig-use"), preset: q(".rig-preset"), run: q(".rig-run"), reply: q(".rig-reply"),
      session: q(".rig-session"), state: q(".rig-state"), fault: q(".rig-fault"), watchdog: q(".rig-watchdog"),
      arm: q(".rig-arm"), disarm: q(".rig-disarm"), clear: q(".rig-clear"), reset: q(".rig-reset"), cmdReply: q(".rig-cmd-reply"),
      counters: q(".rig-counters"),
    };
    this.cells = COUNTERS.map(([label]) => {
      const tr = this.el.counters.insertRow(), th = document.createElement("th"), td = tr.insertCell();
      th.textContent = label;
      tr.prepend(th);
      return td;
    });
    this.el.run.addEventListener("click", () => this.run());
    this.el.arm.addEventListener("click", () => this.command({ cmd: "arm" }));
    this.el.disarm.addEventListener("click", () => this.command({ cmd: "disarm" }));
    this.el.clear.addEventListener("click", () => this.command({ cmd: "clear_fault" }));
    this.el.reset.addEventListener("click", () => this.command({ cmd: "reset" }));
    this.estopButton.addEventListener("click", () => this.estop());
  }

  /** GET /api/rig: shows the panel if the server has a rig; returns the answer. */
  async refresh() {
    const info = await rigInfo();
    this.url = info.url;
    this.root.hidden = !info.url;
    this.el.url.textContent = info.url ?? "";
    const ours = info.session && info.session === this.sessionId, use = `${info.session}|${ours}`;
    if (use !== this.use) {  // redrawn only when it changed (a poll asks every second)
      this.use = use;
      this.el.use.replaceChildren();
      if (ours) this.el.use.textContent = "driven by this page";
      else if (info.session) {
        const a = Object.assign(document.createElement("a"), { href: `/?watch=${encodeURIComponent(info.session)}`, textContent: "watch it" });
        this.el.use.append(`in use by session ${info.session} · `, a);
      } else this.el.use.textContent = "free";
    }
    this.el.run.disabled = this.hardware;
    this.el.run.title = this.hardware ? "this page is on the rig's session" : "";
    return info;
  }

  /** The experiment presets (GET /api/experiments) to run on the rig; rig_lshape_lqr first chosen. */
  setPresets(presets) {
    this.el.preset.replaceChildren(...presets.filter((p) => !p.error).flatMap((p) =>
      p.runs.map((r, i) => new Option(`${p.name} · ${r}`, JSON.stringify([p.name, r]), false, p.name === DEFAULT_PRESET && i === 0))));
  }

  /** The page is on session id now; hardware: its layout names a rig. */
  setSession(id, hardware) {
    if (id !== this.sessionId) this.last = null;
    this.sessionId = id;
    this.hardware = hardware;
    this.el.session.hidden = !hardware;
    this.estopButton.hidden = !hardware;
    this.el.run.disabled = hardware;
    if (!hardware) document.body.classList.remove("rig-armed");
  }

  /** A status of this session (WebSocket push or GET poll): the newest by (epoch, t) is shown. */
  status(s) {
    if (s.id !== this.sessionId) return;
    const l = this.last;
    if (l && (s.epoch < l.epoch || (s.epoch === l.epoch && s.t < l.t))) return;  // an older snapshot arriving late
    this.last = s;
    if (!s.rig) return;
    const state = rigState(s);
    if (state === "E-STOPPED" && this.estopTimes && this.estopTimes.shown === undefined) this.estopTimes.shown = performance.now() - this.estopTimes.pressed;
    this.el.state.textContent = state;
    this.el.state.dataset.state = state;
    document.body.classList.toggle("rig-armed", state === "ARMED");
    // What to do next (docs/protocol.md §5): clear_fault clears the latches, reset starts a run, arm.
    const latched = s.rig.estopped || s.rig.faulted || s.rig.rig_status & (BIT.estop | BIT.watchdog | BIT.fault);
    const why = s.error || s.rig.fault || (state === "E-STOPPED" ? "the rig reports its e-stop latched" : "the rig reports a fault");
    this.el.fault.textContent = state === "E-STOPPED" || state === "faulted"
      ? `${why} — ${latched ? "Clear fault, " : ""}${s.state === "faulted" ? "reset, " : ""}then Arm` : "";
    const wd = watchdogText(s);
    this.el.watchdog.hidden = !wd;
    this.el.watchdog.textContent = wd ?? "";
    const stopped = state === "E-STOPPED" || state === "faulted";
    this.el.arm.disabled = stopped;
    this.el.arm.title = stopped ? "clear the fault and reset first" : "";
    COUNTERS.forEach(([, f], i) => { this.cells[i].textContent = String(f(s)); });
  }

  /** One command on the session's WebSocket, its answer beside the buttons. */
  command(cmd) {
    const el = this.el.cmdReply;
    el.textContent = "…";
    el.className = "reply rig-cmd-reply";
    return this.hooks.send(cmd).then(() => { el.textContent = `${cmd.cmd} ✓`; el.className = "reply rig-cmd-reply ok"; },
      (e) => { el.textContent = `${cmd.cmd}: ${e.detail ?? e.message ?? e}`; el.className = "reply rig-cmd-reply error"; });
  }

  /**
   * The e-stop: the estop command on the session's WebSocket and, if that is not
   * open, refuses, or has no answer within 0.5 s, POST …/estop too. Resolves to the way
   * that answered first: "WebSocket", "REST", or "failed" (neither did).
   */
  estop() {
    const el = this.el.cmdReply, id = this.sessionId, t0 = performance.now();
    // When it was pressed, answered (each way) and shown E-STOPPED [ms after pressing].
    const times = (this.estopTimes = { pressed: t0 });
    let acked = false;
    const ws = this.hooks.send({ cmd: "estop" }).then(() => { acked = true; times.WebSocket = performance.now() - t0; return "WebSocket"; });
    const rest = new Promise((resolve) => {
      ws.catch(resolve);
      setTimeout(resolve, ESTOP_ACK_S * 1000);
    }).then(() => (acked ? new Promise(() => {}) : estopSession(id).then(() => { times.REST = performance.now() - t0; return "REST"; })));
    el.textContent = "e-stop…";
    el.className = "reply rig-cmd-reply";
    this.estopVia = Promise.any([ws, rest]).then((via) => {
      el.textContent = `e-stop sent (${via})`;
      el.className = "reply rig-cmd-reply ok";
      return via;
    }, (e) => {
      el.textContent = `E-STOP FAILED: ${e.errors.map((x) => x.detail ?? x.message ?? x).join("; ")}`;
      el.className = "reply rig-cmd-reply error";
      return "failed";
    });
    return this.estopVia;
  }

  /** "Run on the rig": a hardware session of the chosen preset, then the page switches to it. */
  async run() {
    const el = this.el.reply;
    el.textContent = "connecting to the rig…";
    el.className = "reply rig-reply";
    try {
      const [preset, run] = JSON.parse(this.el.preset.value || JSON.stringify([DEFAULT_PRESET, ""]));
      const created = await createSession({ preset, ...(run ? { run } : {}), hardware: true });
      el.textContent = "";
      await this.hooks.onSession(created);
    } catch (e) {
      el.textContent = e.field && e.status !== 401 && !e.message.startsWith(e.field) ? `${e.field}: ${e.message}` : e.message;
      el.className = "reply rig-reply error";
    }
    this.refresh().catch(() => {});
  }
}
