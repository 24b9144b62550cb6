"""clients/python/flexlab_client.py against a real `flexlab serve` (tests/clients/flexlab_server.py).

The facts checked come from outside the client: the experiment file posted (duration,
Ts, reference, plants, torque limit), docs/protocol.md (the telemetry columns and their
units), docs/experiments.md and docs/model.md (the documented step figures and mode
frequencies), and the server's other routes (state labels, modes).

Environment: FLEXLAB_BIN, FLEXLAB_WEB, FLEXLAB_CONFIG (the config folder the server
reads; the experiments posted by name are read from it too).
"""

import json
import math
import os
import secrets
import subprocess
import sys
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
CLIENT_DIR = os.path.join(HERE, "..", "..", "clients", "python")
sys.path.insert(0, CLIENT_DIR)
sys.path.insert(0, HERE)

from flexlab_client import FlexLab, FlexLabError, parse_columns  # noqa: E402
from flexlab_server import FlexLabServer, free_port  # noqa: E402

CONFIG = os.environ.get("FLEXLAB_CONFIG") or os.path.join(HERE, "..", "..", "config")
TOKEN = secrets.token_hex(16)
server = None


def setUpModule():
    global server
    # With --token the server wants the bearer token on every state-changing request
    # even on loopback (docs/security.md): every POST and DELETE below carries it.
    server = FlexLabServer(["--token", TOKEN]).start()


def tearDownModule():
    if server:
        server.stop()


def experiment_file(name):
    with open(os.path.join(CONFIG, "experiments", name + ".json"), encoding="utf-8") as f:
        return json.load(f)


def lab(**kw):
    return FlexLab(server.url, token=TOKEN, numpy=False, **kw)


class ConfigsAndRuns(unittest.TestCase):
    def test_experiments_are_the_config_files(self):
        names = sorted(f[:-5] for f in os.listdir(os.path.join(CONFIG, "experiments")) if f.endswith(".json"))
        listed = lab().experiments()
        self.assertEqual([e["name"] for e in listed], names)
        fig = next(e for e in listed if e["name"] == "fig3_2_lqr_step")
        self.assertEqual(fig["runs"], experiment_file("fig3_2_lqr_step")["plants"])
        self.assertEqual(fig["system"], "mechanism")

    def test_run_by_name_gives_the_documented_step_and_its_samples(self):
        exp = experiment_file("fig3_2_lqr_step")
        sc = exp["scenario"]
        c = lab()
        st = c.run("fig3_2_lqr_step", timeout=60)
        self.assertEqual(st["state"], "done")
        self.assertEqual(st["runs"], exp["plants"])
        periods = round(sc["duration"] / sc["Ts"])  # 1 s at 1 kHz: 1000
        for r in st["summary"]["runs"]:
            self.assertTrue(r["ok"], r)
            self.assertEqual(r["samples"], periods)

        cols = c.columns(st["id"], "nonlinear")
        labels = c.mechanism("lshape")["state_labels"]
        self.assertEqual(len(labels), 50)
        # docs/protocol.md 3.2: t, the true state, the measurements (no sensors given:
        # every state, H = I), reference, command, disturbance, applied torque, the
        # controller's signals (the LQR's saturation flag).
        expected = (["t"] + ["true." + s for s in labels] + ["y." + s for s in labels] +
                    ["ref.0", "cmd.0", "dist.0", "tau.0", "ctrl.lqr.saturated"])
        self.assertEqual(list(cols), expected)
        for name, v in cols.items():
            self.assertEqual(len(v), periods, name)
            self.assertIsInstance(v, list)
            self.assertTrue(all(isinstance(x, float) and math.isfinite(x) for x in v), name)
        t = cols["t"]
        for k in (0, 1, 500, periods - 1):
            self.assertAlmostEqual(t[k], k * sc["Ts"], places=9)
        self.assertTrue(set(cols["ctrl.lqr.saturated"]) <= {0.0, 1.0})

        # The reference of the file: r0 until the change at 0.05 s, then r1.
        r0 = sc["reference"]["initial"][0]
        change = sc["reference"]["changes"][0]
        r1, t1 = change["value"][0], change["t"]
        for tk, rk in zip(t, cols["ref.0"]):
            self.assertAlmostEqual(rk, r0 if tk < t1 - 1e-9 else r1, places=12)
        tau = cols["tau.0"]
        self.assertLessEqual(max(abs(x) for x in tau), exp["torque_limit"] + 1e-9)

        # The step figures, recomputed from the samples here ...
        q = cols["true.q"]
        step = st["summary"]["step"]["nonlinear"]
        self.assertAlmostEqual(step["step_deg"], math.degrees(r1 - r0), places=9)
        self.assertAlmostEqual(step["overshoot_percent"], (max(q) - r1) / (r1 - r0) * 100, delta=1e-3)
        self.assertAlmostEqual(step["final_error_deg"], math.degrees(q[-1] - r1), delta=1e-9)
        self.assertAlmostEqual(step["torque_max"], max(tau), delta=1e-9)
        self.assertAlmostEqual(step["torque_min"], min(tau), delta=1e-9)
        after = [(tk, qk) for tk, qk in zip(t, q) if tk >= t1 - 1e-9]
        t10 = next(tk for tk, qk in after if qk >= r0 + 0.1 * (r1 - r0))
        t90 = next(tk for tk, qk in after if qk >= r0 + 0.9 * (r1 - r0))
        self.assertAlmostEqual(step["rise_time_s"], t90 - t10, delta=2 * sc["Ts"])
        band = step["settling_tolerance"] * abs(r1 - r0)
        last_out = max(tk for tk, qk in after if abs(qk - r1) > band)
        self.assertAlmostEqual(step["settling_time_s"], last_out + sc["Ts"] - t1, delta=2 * sc["Ts"])
        # ... and as docs/experiments.md tabulates them (rise 0.098 s, settling 0.271 s,
        # overshoot 4.6 %, torque -3.45 … 18.63 N·m; rounded as printed there).
        self.assertAlmostEqual(step["rise_time_s"], 0.098, delta=0.0005)
        self.assertAlmostEqual(step["settling_time_s"], 0.271, delta=0.0005)
        self.assertAlmostEqual(step["overshoot_percent"], 4.6, delta=0.05)
        self.assertAlmostEqual(step["torque_min"], -3.45, delta=0.005)
        self.assertAlmostEqual(step["torque_max"], 18.63, delta=0.005)

    def test_run_of_a_body_records_duration_times_rate_rows(self):
        exp = experiment_file("fig3_2_lqr_step")
        exp["name"] = "client_short"
        exp["plants"] = ["linear"]
        exp["scenario"]["duration"] = 0.25
        exp["scenario"]["Ts"] = 0.002
        c = lab()
        queued = c.run(exp, wait=False)
        self.assertEqual(queued["state"], "queued")
        st = c.wait(queued["id"], timeout=60)
        self.assertEqual((st["name"], st["runs"]), ("client_short", ["linear"]))
        cols = c.columns(st["id"], "linear")
        self.assertEqual(len(cols["t"]), 125)  # 0.25 s / 2 ms
        self.assertAlmostEqual(cols["t"][-1], 0.248, places=9)
        self.assertEqual(c.csv(st["id"], "linear").count("\n"), 126)  # header + rows
        self.assertIn(st["id"], [r["id"] for r in c.runs()])

    def test_example_script_prints_the_step_figures(self):
        env = dict(os.environ, FLEXLAB_TOKEN=TOKEN, PYTHONDONTWRITEBYTECODE="1")
        out = subprocess.run([sys.executable, os.path.join(CLIENT_DIR, "example_run.py"), "--url", server.url],
                             capture_output=True, text=True, timeout=60, env=env)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertIn("step of 4.00° on nonlinear: rise 0.098 s, settling 0.271 s", out.stdout)
        self.assertIn("overshoot 4.6 %", out.stdout)
        self.assertIn("1000 rows × 106 columns", out.stdout)


class LinearModels(unittest.TestCase):
    def test_linearize_shapes_and_the_modes_eigenvalues(self):
        c = lab()
        labels = c.mechanism("lshape")["state_labels"]
        n = len(labels)
        A, B, C, D = c.linearize("lshape", q=90, outputs=["q", "u19"])
        self.assertEqual((len(A), len(A[0])), (n, n))
        self.assertEqual((len(B), len(B[0])), (n, 4))  # the joint torque, the tip force x, y, z
        self.assertEqual((len(C), len(C[0])), (2, n))
        self.assertEqual((len(D), len(D[0])), (2, 4))
        # C measures q and u19 of x, nothing else; D is zero.
        for row, name in zip(C, ["q", "u19"]):
            self.assertEqual([j for j, v in enumerate(row) if v != 0], [labels.index(name)])
            self.assertEqual(row[labels.index(name)], 1.0)
        self.assertTrue(all(v == 0 for row in D for v in row))
        # x = [u̇, q̇, u, q]: the second half of A is d/dt (u, q) = (u̇, q̇).
        half = n // 2
        for i in range(half):
            self.assertEqual(labels[half + i], labels[i][1:])  # "du7" / "u7"
            self.assertEqual([j for j, v in enumerate(A[half + i]) if v != 0], [i])
            self.assertAlmostEqual(A[half + i][i], 1.0, places=12)
        # Each mode of /api/modes is an eigenpair of A: A [λφ; φ] = λ [λφ; φ].
        modes = c.modes("lshape", q=90, count=8)
        self.assertEqual(len(modes), 8)
        for m in modes:
            lam = complex(*m["eigenvalue"])
            v = [lam * p for p in m["shape"]] + [complex(p) for p in m["shape"]]
            self.assertEqual(len(v), n)
            res = max(abs(sum(A[i][j] * v[j] for j in range(n)) - lam * v[i]) for i in range(n))
            self.assertLess(res / (abs(lam) * max(abs(x) for x in v)), 1e-3, m["eigenvalue"])
        # docs/model.md: the first elastic modes at 68.3, 162.8, 186.0 rad/s.
        freqs = [m["frequency_rad_s"] for m in modes if m["oscillatory"]]
        for documented, f in zip([68.3, 162.8, 186.0], freqs):
            self.assertAlmostEqual(f / documented, 1.0, delta=0.005)

    def test_full_state_outputs(self):
        m = lab().linear_model("lshape", q=[45])
        self.assertEqual(m["output_labels"], m["state_labels"])
        self.assertAlmostEqual(m["q_rad"][0], math.radians(45), places=12)


class Errors(unittest.TestCase):
    def assertRefused(self, call, status, field):
        with self.assertRaises(FlexLabError) as cm:
            call()
        e = cm.exception
        self.assertEqual((e.status, e.field), (status, field), str(e))
        self.assertTrue(e.detail)
        return e

    def test_bad_requests_name_the_field(self):
        c = lab()
        e = self.assertRefused(lambda: c.linearize("lshape", q=90, outputs=["nope"]), 400, "outputs")
        self.assertIn("nope", e.detail)
        self.assertRefused(lambda: c.modes("nope", q=0), 404, "mechanism")
        bad = experiment_file("fig3_2_lqr_step")
        bad["scenario"]["Ts"] = -1
        self.assertRefused(lambda: c.run(bad), 400, "experiment.scenario.Ts")
        huge = experiment_file("fig3_2_lqr_step")
        huge["scenario"]["duration"] = 1e5  # 2e8 periods, over --run-max-samples
        self.assertRefused(lambda: c.run(huge), 413, "experiment.scenario.duration")
        self.assertRefused(lambda: c.create_session("live_lshape", speed=50), 400, "body.speed")
        st = c.run("fig3_2_lqr_step", timeout=60)
        e = self.assertRefused(lambda: c.columns(st["id"], "bogus"), 404, "run")
        self.assertIn("nonlinear", e.detail)  # lists the labels it has
        self.assertRefused(lambda: c.run_status("run-999999"), 404, "id")

    def test_token_is_required_to_change_state(self):
        anon = FlexLab(server.url, numpy=False)
        self.assertEqual(anon.health(), {"status": "ok"})  # reading needs no token
        self.assertTrue(anon.experiments())
        self.assertRefused(lambda: anon.create_session("live_lshape"), 401, "token")
        self.assertRefused(lambda: anon.run("fig3_2_lqr_step"), 401, "token")
        wrong = FlexLab(server.url, token="x" * 32, numpy=False)
        self.assertRefused(lambda: wrong.create_session(), 401, "token")

    def test_unreachable_server(self):
        url = f"http://127.0.0.1:{free_port()}"  # nothing listens there
        e = self.assertRefused(lambda: FlexLab(url, timeout=5).health(), None, "")
        self.assertEqual(e.error, "connection failed")

    def test_a_preset_is_its_file(self):
        # GET /api/experiments/{name}: what the server would run by that name, as stored.
        self.assertEqual(lab().experiment("fig4_9_mpc_vs_pid"), experiment_file("fig4_9_mpc_vs_pid"))
        self.assertRefused(lambda: lab().experiment("no_such_preset"), 404, "name")
        self.assertRefused(lambda: lab().run("no_such_preset"), 404, "name")


class Sessions(unittest.TestCase):
    def wait_for(self, what, pred, timeout=5.0):
        deadline = time.monotonic() + timeout
        while True:
            v = what()
            if pred(v):
                return v
            if time.monotonic() > deadline:
                self.fail(f"not reached in {timeout} s: last {v!r}")
            time.sleep(0.05)

    def settled_samples(self, s):
        # The period under way when the pause came in still completes: read the count
        # once two reads 0.1 s apart agree.
        last = s.status()["samples"]
        for _ in range(20):
            time.sleep(0.1)
            now = s.status()["samples"]
            if now == last:
                return now
            last = now
        self.fail(f"a paused session still steps: {last}")

    def test_create_command_telemetry_close(self):
        c = lab()
        s = c.create_session("live_lshape")
        try:
            self.assertRegex(s.id, r"^s[0-9a-f]{10}$")
            self.assertRegex(s.control_key, r"^[0-9a-f]{32}$")
            self.assertEqual(s.ws_url, f"ws://127.0.0.1:{server.port}/ws/sessions/{s.id}"
                                       f"?control={s.control_key}&token={TOKEN}")
            st = s.status()
            self.assertEqual(st["id"], s.id)
            self.assertEqual(st["state"], "running")
            self.assertEqual(st["layout"]["Ts"], 0.001)
            self.assertEqual(st["layout"]["reference_size"], 1)
            self.assertIn(s.id, [x["id"] for x in c.sessions()])

            # The reference set over REST shows in the rows the session records.
            self.assertEqual(s.set_reference(1.66), {})
            cols = self.wait_for(s.telemetry, lambda t: t["ref.0"] and t["ref.0"][-1] == 1.66)
            self.assertEqual(len(cols["t"]), len(cols["ref.0"]))
            # Units as docs/protocol.md tabulates them.
            cols, units = s.telemetry(units=True)
            self.assertEqual((units["t"], units["true.q"], units["true.dq"], units["true.u7"], units["true.du7"],
                              units["tau.0"], units["ref.0"]), ("s", "rad", "rad/s", "m", "m/s", "N·m", "rad"))
            csv_cols, csv_units = parse_columns(s.telemetry_csv(units=True), units_row=True, numpy=False)
            self.assertEqual(csv_units, units)
            self.assertEqual(list(csv_cols), list(cols))

            # Paused, a step of 25 periods runs exactly 25.
            s.pause()
            self.wait_for(s.status, lambda v: v["state"] == "paused")
            before = self.settled_samples(s)
            s.step(25)
            self.wait_for(lambda: s.status()["samples"], lambda n: n >= before + 25)
            time.sleep(0.1)
            self.assertEqual(s.status()["samples"], before + 25)
            self.assertEqual(s.reset(), {"epoch": 2})
            self.assertEqual(s.resume(), {})

            # Refusals name the field.
            with self.assertRaises(FlexLabError) as cm:
                s.set_reference("up")
            self.assertEqual((cm.exception.status, cm.exception.error, cm.exception.field),
                             (400, "bad command", "value"))
            with self.assertRaises(FlexLabError) as cm:
                s.apply_force(node=99, force=[0, 1, 0], duration=0.1)
            self.assertEqual(cm.exception.field, "node")
            with self.assertRaises(FlexLabError) as cm:
                c.session(s.id, "0" * 32).pause()
            self.assertEqual((cm.exception.status, cm.exception.field), (403, "control_key"))
            with self.assertRaises(FlexLabError) as cm:
                s.command("warp", factor=9)
            self.assertEqual(cm.exception.field, "cmd")
            with self.assertRaises(FlexLabError) as cm:  # docs/protocol.md: a simulated rig has no e-stop
                c.session(s.id).estop()
            self.assertEqual((cm.exception.status, cm.exception.field), (400, "cmd"))
            self.assertEqual(s.status()["state"], "running")
        finally:
            s.close()
        with self.assertRaises(FlexLabError) as cm:
            s.status()
        self.assertEqual((cm.exception.status, cm.exception.field), (404, "id"))
        self.assertNotIn(s.id, [x["id"] for x in c.sessions()])
        s.close()  # already gone: not an error

    def test_context_manager_closes_and_loop_analysis(self):
        c = lab()
        with c.create_session("live_lshape", speed=2) as s:
            self.assertEqual(s.created["status"]["speed"], 2)
            loop = s.loop()
            self.assertTrue(loop["analysed"])
            self.assertFalse(loop["unstable"])  # the shipped LQR holds the arm
            self.assertTrue(all(math.hypot(p["re"], p["im"]) < 1 for p in loop["poles"]))
            sid = s.id
        self.assertNotIn(sid, [x["id"] for x in c.sessions()])


if __name__ == "__main__":
    unittest.main()
