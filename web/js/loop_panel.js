// The loop analysis of the running design (GET /api/sessions/{id}/loop, server/loop_report.h):
// closed-loop poles and margins in a line of text, the poles on the pole map (as
// s = ln(z)/Ts, circles beside the open loop's crosses), fetched again after every
// retune once shown.
import { sessionLoop } from "./protocol.js";

const p3 = (v) => (typeof v === "number" && Number.isFinite(v) ? Number(v.toPrecision(3)).toString() : "—");

/** The s-plane equivalents ln(z)/Ts [1/s] of z-plane poles [{re, im}]: [[re, im], …]. */
export function sPlane(poles, Ts) {
  return poles.map(({ re, im }) => [Math.log(Math.hypot(re, im)) / Ts, Math.atan2(im, re) / Ts]);
}

/** One line: what the analysis says (and the unstable poles, if any). */
export function loopText(a) {
  const law = a.controller?.type ?? "?";
  const worst = [...a.poles].filter((p) => p.im >= 0).sort((x, y) => x.zeta - y.zeta)[0];
  const parts = [`closed loop (${law}) at q = ${a.q_deg.map((q) => q.toFixed(2)).join(", ")}°: ${a.poles.length} poles`];
  if (a.unstable > 0) {
    const bad = a.poles.filter((p) => p.abs > 1 + 1e-9 && p.im >= 0).map((p) => `${p3(p.omega_rad_s)} rad/s (ζ ${p3(p.zeta)})`);
    parts.push(`${a.unstable} UNSTABLE: ${bad.join(", ")}`);
  } else {
    parts.push("all stable");
    if (worst) parts.push(`least damped ζ ${p3(worst.zeta)} at ${p3(worst.omega_rad_s)} rad/s`);
  }
  parts.push(a.phase_margin_deg === null ? "phase margin ∞ (|L| never crosses 0 dB)"
    : `phase margin ${p3(a.phase_margin_deg)}° at ${p3(a.gain_crossover_rad_s)} rad/s`);
  parts.push(a.gain_margin_db === null ? "gain margin ∞ (no −180° crossing)"
    : `gain margin ${p3(a.gain_margin_db)} dB at ${p3(a.phase_crossover_rad_s)} rad/s`);
  return parts.join("; ");
}

export class LoopPanel {
  /** info: the text element; analysis: the Analysis whose pole map also draws these poles. */
  constructor(info, analysis) {
    this.info = info;
    this.analysis = analysis;
    this.shown = false;
    this.controller = "";
    this.busy = false;
    this.last = null;
  }

  async load(sessionId) {
    this.shown = true;
    this.sessionId = sessionId;
    this.busy = true;
    this.info.textContent = "…";
    try {
      const a = await sessionLoop(sessionId);
      this.last = a;
      if (!a.analysed) {  // a law without a linear form, or the cable robot: the server says why
        this.info.textContent = `loop analysis: ${a.detail}`;
        this.info.classList.remove("error");
        this.analysis.setClosedLoop([]);
        return;
      }
      this.info.textContent = loopText(a);
      this.info.classList.toggle("error", a.unstable > 0);
      this.analysis.setClosedLoop(sPlane(a.poles, a.Ts));
    } catch (e) {
      this.last = null;
      this.info.textContent = `loop analysis: ${e.field ? `${e.field}: ` : ""}${e.detail ?? e.message}`;
      this.info.classList.remove("error");
      this.analysis.setClosedLoop([]);
    } finally {
      this.busy = false;
    }
  }

  /** status.controller of every status message: analysed again when it changed (once shown). */
  controllerChanged(spec, sessionId) {
    const key = JSON.stringify(spec ?? null);
    if (key === this.controller) return;
    this.controller = key;
    if (this.shown && !this.busy) this.load(sessionId);
  }
}
