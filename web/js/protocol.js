// The live-session protocol, version 3, as docs/protocol.md states it: the binary
// frame, the JSON messages (the subscription among them), the REST calls that create,
// command and e-stop a session, and the access token they carry.
// Nothing here guesses: every offset and field is the document's.

export const PROTOCOL = 3;
export const FRAME_MAGIC = 0x464c5846;
const HEADER = { 2: 64, 3: 72 };
export const FLAG = { running: 1, paused: 2, faulted: 4, stopped: 8, float32: 16 };

/**
 * Decodes a binary frame (docs/protocol.md §3.4) of version 2 or 3 into views on the same
 * buffer: `values` the telemetry as sent (v2 row-major, v3 column-major), poses and state
 * as Float64Array or (a v3 float32 frame) Float32Array. SessionClient then gives the page
 * `telemetry`: row-major in the layout's columns (toLayoutRows).
 */
export function decodeFrame(buf) {
  const dv = new DataView(buf);
  if (buf.byteLength < HEADER[2]) throw new Error("frame shorter than its header");
  if (dv.getUint32(0, true) !== FRAME_MAGIC) throw new Error("not a FlexLab frame");
  const version = dv.getUint16(4, true), header = HEADER[version];
  if (!header) throw new Error(`frame of protocol ${version}`);
  if (dv.getUint16(6, true) !== 1) throw new Error("not a frame message");
  if (buf.byteLength < header) throw new Error("frame shorter than its header");
  const f = {
    version,
    firstSeq: Number(dv.getBigUint64(8, true)),
    rows: dv.getUint32(16, true),
    cols: dv.getUint32(20, true),
    nodes: dv.getUint32(24, true),
    flags: dv.getUint32(28, true),
    t: dv.getFloat64(32, true),
    realTimeFactor: dv.getFloat64(40, true),
    lost: Number(dv.getBigUint64(48, true)),
    stateSize: dv.getUint32(56, true),
    epoch: dv.getUint32(60, true),
    subscription: version === 3 ? dv.getUint32(64, true) : 0,
  };
  const f32 = version === 3 && (f.flags & FLAG.float32) !== 0, size = f32 ? 4 : 8, V = f32 ? Float32Array : Float64Array;
  const nt = f.rows * f.cols, np = f.nodes * 7;
  if (buf.byteLength !== header + size * (nt + 3 * np + f.stateSize)) throw new Error("frame size does not match its header");
  f.columnMajor = version === 3;
  f.values = new V(buf, header, nt);
  f.telemetry = version === 2 ? f.values : null;
  f.poses = new V(buf, header + size * nt, np);
  f.rigidPoses = new V(buf, header + size * (nt + np), np);
  f.equilibriumPoses = new V(buf, header + size * (nt + 2 * np), np);
  f.state = new V(buf, header + size * (nt + 3 * np), f.stateSize);
  return f;
}

/**
 * A v3 frame's telemetry as the layout's rows: row-major, `width` columns, frame column c
 * at layout column index[c]; the columns not subscribed are NaN. Sets f.telemetry and
 * f.cols (= width), so every reader indexes by the layout's columns whatever was sent.
 */
export function toLayoutRows(f, index, width) {
  const out = new Float64Array(f.rows * width).fill(NaN), R = f.rows, v = f.values;
  for (let c = 0; c < index.length; c++) {
    const j = index[c];
    if (j < 0) continue;
    for (let r = 0; r < R; r++) out[r * width + j] = v[c * R + r];
  }
  f.telemetry = out;
  f.sentCols = f.cols;
  f.cols = width;
  return f;
}

/** The state a frame's flags name. */
export function frameState(flags) {
  if (flags & FLAG.stopped) return "stopped";
  if (flags & FLAG.faulted) return "faulted";
  if (flags & FLAG.paused) return "paused";
  return "running";
}

// The server's access token (docs/protocol.md §2), from the page's own URL
// (?token=…, as `flexlab serve` prints it); "" = none: a loopback server without
// a rig needs none. REST calls send it as a bearer token, WebSocket URLs as ?token=.
let accessToken = "";
export function setAccessToken(token) { accessToken = token || ""; }
/** The message of a 401 (docs/protocol.md §8.3: a state-changing request without the token). */
export const TOKEN_NEEDED = "this server needs its access token: open the URL it printed";

/** path with the access token added to its query (unchanged without a token). */
export function withToken(path) {
  if (!accessToken) return path;
  return `${path}${path.includes("?") ? "&" : "?"}token=${encodeURIComponent(accessToken)}`;
}

async function rest(method, path, body, key) {
  const headers = { "Content-Type": "application/json" };
  if (key) headers["X-Control-Key"] = key;
  if (accessToken) headers.Authorization = `Bearer ${accessToken}`;
  const res = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  const json = text ? JSON.parse(text) : {};
  if (!res.ok) {
    const e = new Error(res.status === 401 ? TOKEN_NEEDED : json.detail || `${res.status}`);
    Object.assign(e, { status: res.status, field: json.field, reply: json, detail: e.message });
    throw e;
  }
  return json;
}

/** POST /api/sessions: {id, control_key, ws, watch, status}; body {preset, run, speed, hardware}. */
export const createSession = (body = {}) => rest("POST", "/api/sessions", body);
/** GET /api/sessions/{id}: its status and layout. */
export const sessionStatus = (id) => rest("GET", `/api/sessions/${encodeURIComponent(id)}`);
/** GET /api/sessions/{id}/loop: the running design's closed-loop poles, loop gain and margins (server/loop_report.h). */
export const sessionLoop = (id) => rest("GET", `/api/sessions/${encodeURIComponent(id)}/loop`);
/** GET /api/labs: [{name, title, preset, tasks}] — the lab sheets (config/labs/). */
export const labList = () => rest("GET", "/api/labs");
/** GET /api/labs/{name}: {name, title, preset, text (Markdown), tasks: [{id, text, conditions}]}. */
export const labSheet = (name) => rest("GET", `/api/labs/${encodeURIComponent(name)}`);
/** DELETE /api/sessions/{id} (the control key needed): {deleted: id}. */
export const deleteSession = (id, key) => rest("DELETE", `/api/sessions/${encodeURIComponent(id)}`, undefined, key);
/** GET /api/robots/{name}/workspace: the wrench-feasible workspace map (theta [deg], wrench [Fx, Fy, M], grid). */
export const robotWorkspace = (name, theta, wrench, grid = 41) =>
  rest("GET", `/api/robots/${encodeURIComponent(name)}/workspace?theta=${theta}&wrench=${wrench.join(",")}&grid=${grid}`);
/** GET /api/rig: {url: "udp://…" or null, session: id or null}. */
export const rigInfo = () => rest("GET", "/api/rig");
/** POST /api/sessions/{id}/estop: a hardware session's e-stop, no control key (the token if the server has one). */
export const estopSession = (id) => rest("POST", `/api/sessions/${encodeURIComponent(id)}/estop`);

/**
 * A progress message's event (docs/protocol.md §3.5a) as one line: a D-K iteration
 * ("dk_iteration": γ of the K-step, the peak μ and where, the controller's order).
 */
export function progressText(e) {
  if (e?.step !== "dk_iteration") return `designing… (${e?.step ?? "a step"})`;
  const p = (v) => (Number.isFinite(v) ? Number(v.toPrecision(3)).toString() : String(v));
  return `D-K iteration ${e.iteration}: γ ${p(e.gamma)}, peak μ ${p(e.peak_mu)} at ${p(e.peak_omega)} rad/s (${e.controller_states} states)`;
}

/**
 * One WebSocket connection to a session, reconnecting with back-off when it drops.
 * handlers: onHello, onLayout, onStatus, onFrame(frame, layout), onLag, onProgress(message), onConnection(state, detail).
 * send(cmd, {onProgress}) resolves with the ack's result or rejects with {field, detail};
 * onProgress(event, message) gets each progress message of that command before its answer (§3.5a).
 */
export class SessionClient {
  constructor(path, handlers) {
    this.path = path;
    this.h = handlers;
    this.layouts = new Map();
    this.subscriptions = new Map();  // number → {epoch, columns, precision, index}: what its frames carry
    this.pending = new Map();
    this.nextId = 1;
    this.closed = false;
    this.retry = 250;
    this.connect();
  }

  connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    const path = `${this.path}${this.path.includes("?") ? "&" : "?"}protocol=${PROTOCOL}`;
    const ws = new WebSocket(`${proto}//${location.host}${withToken(path)}`);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    this.h.onConnection?.("connecting");
    ws.onopen = () => {
      this.retry = 250;
      this.subscriptions.clear();
      this.h.onConnection?.("open");
    };
    ws.onmessage = (ev) => this.receive(ev.data);
    ws.onclose = (ev) => {
      for (const [, p] of this.pending) p.reject({ field: "", detail: "connection closed" });
      this.pending.clear();
      if (this.closed || ev.code === 1001) {
        this.h.onConnection?.("closed", ev.reason || "session ended");
        return;
      }
      this.h.onConnection?.("reconnecting", `closed (${ev.code}); retrying in ${this.retry} ms`);
      setTimeout(() => this.connect(), this.retry);
      this.retry = Math.min(this.retry * 2, 5000);
    };
  }

  receive(data) {
    if (typeof data !== "string") {
      let f;
      try {
        f = decodeFrame(data);
      } catch (e) {  // a malformed frame: drop it and reconnect (docs/protocol.md §9)
        this.h.onConnection?.("reconnecting", `bad frame: ${e.message}`);
        this.ws.close(4002, "bad frame");
        return;
      }
      const layout = this.layouts.get(f.epoch);
      if (f.version === 3) {  // into the layout's columns (subscription 0: every column, in order)
        const sub = f.subscription ? this.subscriptions.get(f.subscription) : null;
        if (!layout || (f.subscription && sub?.epoch !== f.epoch)) return;  // (announced before its frames: not reached)
        toLayoutRows(f, sub ? sub.index : layout.columns.map((_, i) => i), layout.columns.length);
      }
      this.h.onFrame?.(f, layout);
      return;
    }
    const m = JSON.parse(data);
    switch (m.type) {
      case "hello":
        if (m.protocol !== PROTOCOL) {
          this.closed = true;
          this.ws.close(4000, "unsupported protocol");
          this.h.onConnection?.("closed", `the server speaks protocol ${m.protocol}, this page ${PROTOCOL}`);
          return;
        }
        this.h.onHello?.(m);
        break;
      case "layout":
        this.layouts.set(m.epoch, m);
        // Frames of the previous run may still come (its last rows); older ones do not.
        for (const e of this.layouts.keys()) if (e < m.epoch && e !== this.lastEpoch) this.layouts.delete(e);
        this.lastEpoch = m.epoch;
        this.h.onLayout?.(m);
        break;
      case "status":
        this.h.onStatus?.(m);
        break;
      case "lag":
        this.h.onLag?.(m);
        break;
      case "subscription":  // the subscription's names in a new run's columns (§3.8)
        this.remember(m);
        break;
      case "progress": {  // a long design's step (§3.5a), before the command's ack or error
        this.pending.get(m.id)?.onProgress?.(m.event, m);
        this.h.onProgress?.(m);
        break;
      }
      case "ack":
      case "error": {
        const p = this.pending.get(m.id);
        if (!p) break;
        this.pending.delete(m.id);
        if (m.type === "ack" && m.cmd === "subscribe") this.remember(m.result);
        if (m.type === "ack") p.resolve(m.result);
        else p.reject({ field: m.field, detail: m.detail });
        break;
      }
    }
  }

  send(command, { onProgress } = {}) {
    return new Promise((resolve, reject) => {
      if (!this.ws || this.ws.readyState !== WebSocket.OPEN) {
        reject({ field: "", detail: "not connected" });
        return;
      }
      const id = this.nextId++;
      this.pending.set(id, { resolve, reject, onProgress });
      this.ws.send(JSON.stringify({ ...command, id }));
    });
  }

  /**
   * Subscribes this connection's frames to `columns` (layout column names; null: every one)
   * as "float32" or "float64" (§5 subscribe). Resolves with {subscription, epoch, columns, precision}.
   */
  subscribe(columns, precision = "float32") {
    return this.send({ cmd: "subscribe", columns, precision });
  }

  // A subscription's column list, as indices into its epoch's layout.
  remember(m) {
    const layout = this.layouts.get(m.epoch);
    if (!layout) return;
    this.subscriptions.set(m.subscription, { ...m, index: m.columns.map((c) => layout.columns.indexOf(c)) });
    for (const k of this.subscriptions.keys()) if (k < m.subscription - 8) this.subscriptions.delete(k);
  }

  /** Closes the connection for good; no handler is called after this. */
  close() {
    this.closed = true;
    this.h = {};
    this.ws?.close();
  }
}
