"""A client for the REST API of FlexLab's server (``flexlab serve``).

Python standard library only (urllib.request, json). When numpy can be imported,
columns and matrices come back as numpy arrays, otherwise as lists (choose with
``FlexLab(numpy=True | False)``; the default, None, uses numpy when it is there).

Units are SI throughout, as the server's: s, m, rad, N, N·m; the one exception is
the joint angle ``q`` given to ``linearize`` and ``modes``, in degrees, as the
REST query takes it. docs/protocol.md describes the live sessions, the served
OpenAPI document (``FlexLab.openapi()``, GET /api/openapi.json) every route.

    from flexlab_client import FlexLab
    lab = FlexLab("http://127.0.0.1:8080")
    status = lab.run("fig3_2_lqr_step")             # POST /api/runs, then poll
    print(status["summary"]["step"]["nonlinear"]["overshoot_percent"])
    cols = lab.columns(status["id"], "nonlinear")    # {"t": [...], "true.q": [...], ...}
    A, B, C, D = lab.linearize("lshape", q=90, outputs=["q", "u19"])
    with lab.create_session("live_lshape") as s:     # a live session, closed on exit
        s.set_reference(1.66)                        # [rad]
        rows = s.telemetry()                         # the last 10 s, every period

Every error the server answers (4xx, 5xx) raises ``FlexLabError`` carrying the
HTTP status and the server's ``error``, ``field`` and ``detail``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import time
import urllib.error
import urllib.parse
import urllib.request

__all__ = ["FlexLab", "Session", "FlexLabError", "parse_columns"]

try:  # optional
    import numpy as _np
except ImportError:  # pragma: no cover - depends on the machine
    _np = None


class FlexLabError(Exception):
    """An error answer of the server, or a failure to reach it.

    Attributes:
        status: the HTTP status (400, 401, 403, 404, 413, 429, 503, ...), or None
            when there was no HTTP answer (connection refused, timeout) or a
            scripted run failed on the server (``error`` "run failed").
        error: the server's short error ("bad request", "not found", ...).
        field: the field the server names: a query parameter ("outputs"), a body
            field ("body.speed", "experiment.scenario.Ts"), a command field
            ("value"), "token", "control_key", ...; "" when it names none.
        detail: the server's explanation.
        body: the decoded JSON error body (dict), or the raw text when it was not
            JSON, or None.
    """

    def __init__(self, status, error, field="", detail="", body=None):
        self.status = status
        self.error = error
        self.field = field
        self.detail = detail
        self.body = body
        where = f" (field {field!r})" if field else ""
        code = f"{status} " if status is not None else ""
        super().__init__(f"{code}{error}{where}: {detail}")


def _want_numpy(flag):
    if flag is None:
        return _np is not None
    if flag and _np is None:
        raise ImportError("numpy=True but numpy cannot be imported")
    return bool(flag)


def _number(text):
    # The CSV writer prints shortest-form doubles; a cell that is empty or "nan"
    # is a value the run did not have (NaN).
    text = text.strip()
    return float(text) if text else math.nan


def parse_columns(text, units_row=False, numpy=None):
    """Parses a FlexLab CSV (a header of column names, one line per control period).

    Args:
        text: the CSV text.
        units_row: True when the second line is each column's unit (session
            telemetry fetched with ``units=row``).
        numpy: as for ``FlexLab``; None uses numpy when it can be imported.

    Returns:
        ``{column name: values}`` (floats; NaN where a cell is empty or "nan"), in
        the file's column order; with ``units_row`` a pair ``(columns, units)``
        where ``units`` is ``{column name: unit}`` ("s", "rad", "N·m", "1" for a
        flag, "" where not known).
    """
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        raise ValueError("empty CSV") from None
    units = None
    if units_row:
        units = dict(zip(header, next(reader)))
    values = [[] for _ in header]
    for line in reader:
        if not line:
            continue
        if len(line) != len(header):
            raise ValueError(f"CSV line with {len(line)} cells under a header of {len(header)}")
        for i, cell in enumerate(line):
            values[i].append(_number(cell))
    use_np = _want_numpy(numpy)
    cols = {name: (_np.asarray(v, dtype=float) if use_np else v) for name, v in zip(header, values)}
    return (cols, units) if units_row else cols


class FlexLab:
    """A FlexLab server's REST API.

    Args:
        base_url: the server, e.g. "http://127.0.0.1:8080" (``flexlab serve``'s
            default).
        token: the server's access token, sent as ``Authorization: Bearer`` on
            every request. Needed for state-changing requests (POST, DELETE) by a
            server bound off loopback, or started with ``--token`` or ``--rig``
            (docs/security.md); None otherwise.
        timeout: seconds to wait for one HTTP answer. The server cancels its own
            long computations after 60 s (``--compute-deadline``).
        numpy: True: columns and matrices as numpy arrays; False: lists; None
            (default): numpy arrays when numpy can be imported.
    """

    def __init__(self, base_url="http://127.0.0.1:8080", token=None, timeout=90.0, numpy=None):
        self.base_url = base_url.rstrip("/")
        self.token = token
        self.timeout = timeout
        self.numpy = _want_numpy(numpy)

    # -- HTTP -------------------------------------------------------------------

    def request(self, method, path, query=None, body=None, headers=None, text=False):
        """One HTTP request to the server.

        Args:
            method: "GET", "POST", "DELETE", ...
            path: the route, e.g. "/api/modes".
            query: a dict of query parameters (None values are left out).
            body: a dict/list sent as JSON, or a str sent as it is (JSON text).
            headers: extra headers.
            text: True to return the body as text instead of decoding JSON.

        Returns:
            The decoded JSON answer (or its text).

        Raises:
            FlexLabError: the server answered 4xx/5xx, or could not be reached.
        """
        url = self.base_url + path
        if query:
            q = {k: v for k, v in query.items() if v is not None}
            if q:
                url += "?" + urllib.parse.urlencode(q, safe=",")
        data = None
        hdrs = {"Accept": "application/json"}
        if body is not None:
            data = (body if isinstance(body, str) else json.dumps(body)).encode("utf-8")
            hdrs["Content-Type"] = "application/json"
        if self.token:
            hdrs["Authorization"] = "Bearer " + self.token
        hdrs.update(headers or {})
        req = urllib.request.Request(url, data=data, headers=hdrs, method=method)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as resp:
                payload = resp.read().decode("utf-8")
        except urllib.error.HTTPError as e:
            raw = e.read().decode("utf-8", errors="replace")
            try:
                err = json.loads(raw)
            except ValueError:
                raise FlexLabError(e.code, e.reason or "error", "", raw, raw) from None
            if not isinstance(err, dict):
                raise FlexLabError(e.code, e.reason or "error", "", raw, err) from None
            raise FlexLabError(e.code, err.get("error", e.reason or "error"), err.get("field", ""),
                               err.get("detail", ""), err) from None
        except (urllib.error.URLError, OSError) as e:
            reason = getattr(e, "reason", e)
            raise FlexLabError(None, "connection failed", "", f"{method} {url}: {reason}") from None
        if text:
            return payload
        return json.loads(payload) if payload else None

    def _get(self, path, **query):
        return self.request("GET", path, query=query)

    def _matrix(self, rows):
        return _np.asarray(rows, dtype=float) if self.numpy else rows

    # -- the server and its configs --------------------------------------------

    def health(self):
        """GET /api/health: ``{"status": "ok"}`` while the server runs."""
        return self._get("/api/health")

    def version(self):
        """GET /api/version: ``{"name": "flexlab", "version", "protocol"}`` (the
        live protocol's version, docs/protocol.md)."""
        return self._get("/api/version")

    def openapi(self):
        """GET /api/openapi.json: the OpenAPI 3 document of every route (dict)."""
        return self._get("/api/openapi.json")

    def experiments(self):
        """GET /api/experiments: the presets of the server's config/experiments/,
        sorted by name: ``[{"name", "title", "system" ("mechanism" or
        "cable_robot"), "runs": [run label, ...]}]``. A run label is the plant
        ("nonlinear", "linear") or "<variant>_<plant>"."""
        return self._get("/api/experiments")

    def mechanisms(self):
        """GET /api/mechanisms: ``[{"name", "description", "joints", "states"}]``."""
        return self._get("/api/mechanisms")

    def mechanism(self, name):
        """GET /api/mechanisms/{name}: ``{"name", "config", "state_labels", "joints",
        "tip_node"}``; state labels as in the telemetry columns (du7 … dq, u7 … q)."""
        return self._get("/api/mechanisms/" + urllib.parse.quote(name, safe=""))

    # -- scripted runs ----------------------------------------------------------

    def _experiment_body(self, experiment):
        if isinstance(experiment, dict):
            return experiment
        if not isinstance(experiment, str):
            raise TypeError("experiment: a dict (the experiment JSON), a .json file or a preset name")
        if experiment.endswith(".json") or os.sep in experiment or os.path.isfile(experiment):
            with open(experiment, encoding="utf-8") as f:
                return json.load(f)
        return self.experiment(experiment)

    def experiment(self, name):
        """GET /api/experiments/{name}: a preset's experiment JSON as the server stores it
        (config/experiments/<name>.json), to change and submit (``run``, ``submit``).

        Raises:
            FlexLabError: 404 (field "name") for no such preset, 400 for a malformed name.
        """
        return self._get("/api/experiments/" + urllib.parse.quote(name, safe=""))

    def submit(self, experiment):
        """Queues a scripted run (POST /api/runs) and returns its id ("run-<n>").

        Args:
            experiment: the experiment JSON as a dict (as in config/experiments/),
                a path to a .json file, or a preset name (fetched with ``experiment``).

        Raises:
            FlexLabError: 400 naming the bad field (e.g. "experiment.scenario.Ts"),
                413 over a run budget, 429 when 16 runs wait, 507 over the results
                quota, 401 without the token a server needs.
        """
        return self.request("POST", "/api/runs", body=self._experiment_body(experiment))["id"]

    def run_status(self, run_id):
        """GET /api/runs/{id}: ``{"id", "state" (queued, running, done, failed),
        "name", "runs": [label, ...], "summary"?, "error"?}``. A done run's
        ``summary`` holds per run ``runs[i]`` {plant, samples, t_end [s], ok,
        wall_time_s, ...} and the figures its ``report`` asked for, e.g.
        ``summary["step"][label]`` (rise_time_s, settling_time_s,
        overshoot_percent, final_error_deg, torque_min/max [N·m], ...)."""
        return self._get("/api/runs/" + urllib.parse.quote(run_id, safe=""))

    def runs(self):
        """GET /api/runs: every run's status without its summary, oldest first."""
        return self._get("/api/runs")

    def wait(self, run_id, timeout=600.0, poll=0.1):
        """Polls a run until it is done or failed and returns its status.

        Raises:
            FlexLabError: the run failed on the server (status None, error
                "run failed", detail the server's reason).
            TimeoutError: not finished within ``timeout`` seconds.
        """
        deadline = time.monotonic() + timeout
        delay = poll
        while True:
            st = self.run_status(run_id)
            if st["state"] == "done":
                return st
            if st["state"] == "failed":
                raise FlexLabError(None, "run failed", "", st.get("error", ""), st)
            if time.monotonic() > deadline:
                raise TimeoutError(f"{run_id} is still {st['state']} after {timeout} s")
            time.sleep(delay)
            delay = min(delay * 1.5, 2.0)

    def run(self, experiment, wait=True, timeout=600.0):
        """Runs an experiment on the server (POST /api/runs) and, with ``wait``,
        polls until it is finished.

        Args:
            experiment: a dict, a .json file or a preset name (see ``submit``).
            wait: False returns at once with ``{"id", "state": "queued", "href"}``.
            timeout: seconds to wait for the run to finish.

        Returns:
            The finished run's status (see ``run_status``). A run whose plant
            diverged is "done" with ``summary["runs"][i]["ok"]`` false.
        """
        run_id = self.submit(experiment)
        if not wait:
            return {"id": run_id, "state": "queued", "href": "/api/runs/" + run_id}
        return self.wait(run_id, timeout=timeout)

    def csv(self, run_id, run_label):
        """A finished run's samples as CSV text (GET /api/runs/{id}?format=csv&run=<label>):
        a header of column names (t, true.<state>, y.<state>, ref.<i>, cmd.<i>,
        dist.<i>, tau.<i>, ctrl.<signal>, est.<state>; docs/protocol.md, section
        3.2), then one line per control period. The server offers no units row
        for a run's CSV; the units per column are those of docs/protocol.md.

        Raises:
            FlexLabError: 404 field "run" for a label the run does not have (the
                detail lists its labels), 409 while it is not done.
        """
        return self.request("GET", "/api/runs/" + urllib.parse.quote(run_id, safe=""),
                            query={"format": "csv", "run": run_label}, text=True)

    def columns(self, run_id, run_label):
        """A finished run's samples as ``{column name: values}`` (see ``csv``):
        every column has one value per control period, duration / Ts of them."""
        return parse_columns(self.csv(run_id, run_label), numpy=self.numpy)

    # -- linear models ----------------------------------------------------------

    @staticmethod
    def _angles(q):
        if isinstance(q, (int, float)):
            return repr(float(q))
        return ",".join(repr(float(a)) for a in q)

    def linear_model(self, mechanism="lshape", q=90.0, outputs=None):
        """GET /api/linearize: the linear model about the static equilibrium at q.

        Args:
            mechanism: a mechanism of the server's config/mechanisms/.
            q: joint angle(s) [deg], one per joint (a number or a sequence).
            outputs: state labels measured (e.g. ["q", "u19"]); None: the whole state.

        Returns:
            The server's JSON: "F", "G", "H", "D" (dx/dt = F x + G w, y = H x + D w,
            about the equilibrium), "state_labels" (x = [du…, dq, u…, q]),
            "input_labels" (w: the joint torques, then the tip forces), "output_labels",
            "x_e", "input_e" (the equilibrium state and inputs), "q_rad".
        """
        outs = ",".join(outputs) if outputs else None
        return self._get("/api/linearize", mechanism=mechanism, q=self._angles(q), outputs=outs)

    def linearize(self, mechanism="lshape", q=90.0, outputs=None):
        """(A, B, C, D) of ``linear_model`` (its F, G, H, D): A is n × n over the
        state [u̇, q̇, u, q] (n = 2 × coordinates; 50 for lshape), B n × inputs
        (the joint torque [N·m] then the tip force [N]), C outputs × n, D
        outputs × inputs. numpy arrays or lists of rows."""
        m = self.linear_model(mechanism, q, outputs)
        return tuple(self._matrix(m[k]) for k in ("F", "G", "H", "D"))

    def modes(self, mechanism="lshape", q=90.0, count=None):
        """GET /api/modes: the modes at q [deg]: ``[{"eigenvalue": [re, im] (1/s),
        "frequency_rad_s", "frequency_hz", "damping" (ζ), "oscillatory",
        "shape": [one entry per coordinate u7 … q]}]``, slowest first."""
        return self._get("/api/modes", mechanism=mechanism, q=self._angles(q), count=count)["modes"]

    # -- live sessions -----------------------------------------------------------

    def create_session(self, preset=None, experiment=None, run=None, speed=None):
        """Starts a live session (POST /api/sessions), paced to the wall clock.

        Args:
            preset: an experiment of the server's config/experiments/ (the server's
                default: "live_lshape", the L-shape held at 90° by LQR at 1 kHz).
            experiment: a whole experiment JSON (dict) instead of a preset.
            run: which run of the experiment (its label); None: the first.
            speed: simulated seconds per wall second, 0.1 … 10 (default 1).

        Returns:
            A ``Session`` (its ``created`` attribute holds the server's 201 answer).

        Raises:
            FlexLabError: 400 naming the field ("body.speed", "body.preset", …),
                429 at the session caps (32, 8 per client address).
        """
        body = {k: v for k, v in (("preset", preset), ("experiment", experiment), ("run", run),
                                  ("speed", speed)) if v is not None}
        created = self.request("POST", "/api/sessions", body=body)
        return Session(self, created["id"], created["control_key"], created)

    def session(self, session_id, control_key=None):
        """A ``Session`` handle on an existing session (without the control key it
        can only read: status, telemetry, loop)."""
        return Session(self, session_id, control_key, None)

    def sessions(self):
        """GET /api/sessions: every live session's status, ordered by id."""
        return self._get("/api/sessions")


class Session:
    """One live session (docs/protocol.md). Commands go over REST
    (POST /api/sessions/{id}/commands) with the control key; the WebSocket
    stream (``ws_url``) needs a WebSocket library and is not used here.

    Attributes:
        id: the session's id ("s" and 10 hex digits).
        control_key: the key that gives control rights (None: read only).
        created: the server's answer to POST /api/sessions (or None).
    """

    def __init__(self, lab, session_id, control_key, created):
        self.lab = lab
        self.id = session_id
        self.control_key = control_key
        self.created = created
        self._next_id = 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return f"Session({self.id!r})"

    @property
    def path(self):
        return "/api/sessions/" + self.id

    @property
    def ws_url(self):
        """The control WebSocket's URL (ws://host:port/ws/sessions/{id}?control=…,
        with &token=… when the client has a token)."""
        base = "ws" + self.lab.base_url[len("http"):] if self.lab.base_url.startswith("http") else self.lab.base_url
        url = f"{base}/ws/sessions/{self.id}"
        q = {}
        if self.control_key:
            q["control"] = self.control_key
        if self.lab.token:
            q["token"] = self.lab.token
        return url + ("?" + urllib.parse.urlencode(q) if q else "")

    def _key_header(self):
        return {"X-Control-Key": self.control_key} if self.control_key else {}

    def status(self):
        """GET /api/sessions/{id}: the status (state "running", "paused" or
        "faulted"; t [s]; samples; controller; plant_overrides; steps: the step
        reports [s, °, N·m]; …) and "layout": the current run's columns, units,
        state_labels, Ts [s], reference_size, telemetry_capacity, …"""
        return self.lab._get(self.path)

    def command(self, cmd, **fields):
        """Runs one command (docs/protocol.md, section 5) and returns its ack's
        ``result`` (set_controller: {"controller"}; set_plant: {"plant_overrides"};
        preset, reset: {"epoch"}; others: {}). Fields given as None are left out.

        Raises:
            FlexLabError: 400 "bad command" naming the field ("value", "node",
                "spec.type", "cmd", …), 403 field "control_key" without the right
                key, 429 over 50 commands per second.
        """
        return self._send(cmd, {k: v for k, v in fields.items() if v is not None})

    def _send(self, cmd, fields):
        body = {"id": self._next_id, "cmd": cmd, **fields}
        self._next_id += 1
        ack = self.lab.request("POST", self.path + "/commands", body=body, headers=self._key_header())
        return ack.get("result", {})

    def set_reference(self, value, ramp=None):
        """The reference [rad] (a number, a list of reference_size numbers, or
        None: back to the scenario's), reached linearly over ``ramp`` seconds."""
        if value is None:
            return self._send("set_reference", {"value": None})
        return self.command("set_reference", value=value, ramp=ramp)

    def set_controller(self, spec=None, patch=None):
        """A new controller: a whole ``spec`` ({"type": "lqr", …}) or a merge
        ``patch`` of the current one; designed, then switched in bumplessly."""
        return self.command("set_controller", spec=spec, patch=patch)

    def set_plant(self, **overrides):
        """Plant overrides merged onto the current ones: E_scale, rho_scale,
        length_scale, damping_scale (factors), zero_gravity, zero_damping."""
        return self.command("set_plant", overrides=overrides)

    def apply_force(self, node, force, duration, moment=None):
        """A force pulse [N, global frame] on ``node`` (1-based) for ``duration`` s."""
        return self.command("apply_force", node=node, force=list(force), duration=duration,
                            moment=list(moment) if moment is not None else None)

    def pause(self):
        """Stops stepping."""
        return self.command("pause")

    def resume(self):
        """Steps again at the session's speed."""
        return self.command("resume")

    def step(self, count=1):
        """While paused: runs ``count`` more control periods."""
        return self.command("step", count=count)

    def reset(self):
        """A new run from the initial state, keeping the controller and plant."""
        return self.command("reset")

    def set_speed(self, value):
        """Simulated seconds per wall second, 0.1 … 10."""
        return self.command("speed", value=value)

    def telemetry(self, units=False):
        """GET /api/sessions/{id}/telemetry: the rows the current run keeps (the
        last ``telemetry_capacity`` periods, 10 s at 1 kHz).

        Returns:
            ``{column name: values}`` (NaN where a controller does not report a
            signal); with ``units`` a pair ``(columns, units)``, ``units`` being
            ``{column name: unit}`` ("s", "rad", "N·m", ...).
        """
        t = self.lab._get(self.path + "/telemetry")
        names = t["columns"]
        values = [[] for _ in names]
        for row in t["rows"]:
            for i, v in enumerate(row):
                values[i].append(math.nan if v is None else float(v))
        cols = {n: (_np.asarray(v, dtype=float) if self.lab.numpy else v) for n, v in zip(names, values)}
        if units:
            return cols, dict(zip(names, t.get("units", [""] * len(names))))
        return cols

    def telemetry_csv(self, units=False):
        """The same rows as CSV text; ``units`` adds a second line of units."""
        return self.lab.request("GET", self.path + "/telemetry",
                                query={"format": "csv", "units": "row" if units else None}, text=True)

    def loop(self):
        """GET /api/sessions/{id}/loop: the loop analysis of the running controller
        at the present angle (closed-loop poles, gain margin [dB], phase margin
        [deg], crossovers [rad/s]); ``{"analysed": false, "field", "detail"}``
        when the controller has no linear form (MPC, hybrid)."""
        return self.lab._get(self.path + "/loop")

    def estop(self):
        """POST /api/sessions/{id}/estop: a hardware session's e-stop (motors off
        at once, latched; the run faults). Needs no control key, only the token
        where the server wants one. A simulated session refuses it: FlexLabError
        400 field "cmd"."""
        return self.lab.request("POST", self.path + "/estop").get("result", {})

    def close(self):
        """Stops and removes the session (DELETE /api/sessions/{id}). A session
        already gone (deleted, expired after 600 s idle) is not an error here."""
        try:
            self.lab.request("DELETE", self.path, headers=self._key_header())
        except FlexLabError as e:
            if e.status != 404:
                raise
