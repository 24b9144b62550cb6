#!/usr/bin/env python3
"""Runs a shipped experiment on a FlexLab server and prints its step figures.

    build/server/flexlab serve --port 8080 &
    python3 clients/python/example_run.py                       # fig3_2_lqr_step
    python3 clients/python/example_run.py fig6_5_hybrid --url http://127.0.0.1:8080

fig3_2_lqr_step (the LQR 4° step at q = 90°, 1 s at 1 kHz on the nonlinear and the
linear plant) takes about half a second on the server.
"""

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from flexlab_client import FlexLab, FlexLabError  # noqa: E402



def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("experiment", nargs="?", default="fig3_2_lqr_step",
                   help="a preset name (GET /api/experiments lists them) or a .json file")
    p.add_argument("--url", default="http://127.0.0.1:8080", help="the server (default %(default)s)")
    p.add_argument("--token", default=os.environ.get("FLEXLAB_TOKEN"),
                   help="the server's access token, if it needs one (default $FLEXLAB_TOKEN)")
    a = p.parse_args()

    lab = FlexLab(a.url, token=a.token, numpy=False)
    try:
        st = lab.run(a.experiment, timeout=300)
    except FlexLabError as e:
        print(f"example_run: {e}", file=sys.stderr)
        return 1
    summary = st["summary"]
    print(f"{st['id']}: {summary['name']} — {summary.get('title', '')}")
    for r in summary["runs"]:
        print(f"  run {r['run']}: {r['samples']} periods of {r['Ts']} s, ok={r['ok']}, "
              f"{r['wall_time_s']:.3f} s on the server")
    steps = summary.get("step", {})
    if not steps:
        print("  (this experiment's report has no step figures)")
    for label, s in steps.items():
        print(f"  step of {s['step_deg']:.2f}° on {label}: rise {s['rise_time_s']:.3f} s, "
              f"settling {s['settling_time_s']:.3f} s (±{100 * s['settling_tolerance']:.0f} %), "
              f"overshoot {s['overshoot_percent']:.1f} %, final error {s['final_error_deg']:+.4f}°, "
              f"torque {s['torque_min']:.2f} … {s['torque_max']:.2f} N·m")
    # The samples of the first run: the joint angle at the end of the record.
    label = st["runs"][0]
    cols = lab.columns(st["id"], label)
    q_end = cols["true.q"][-1]
    print(f"  {label}: {len(cols['t'])} rows × {len(cols)} columns; q at t = {cols['t'][-1]:.3f} s: "
          f"{math.degrees(q_end):.3f}°")
    return 0


if __name__ == "__main__":
    sys.exit(main())
