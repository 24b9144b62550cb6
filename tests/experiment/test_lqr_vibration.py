"""Thesis ch. 3 (Figs. 3.3/3.4): "vibrations are suppressed after 0.05 s approximately"
after the 4 deg LQR step, read as the oscillatory part of the elastic coordinates (the
vibration about the quasi-static deflection the swing causes: scripts/oscillatory_part).
Runs fig3_2_lqr_step with `flexlab run` and checks that part of u7, u17, u24, u25 is
below 5 % of its peak within 0.03 ... 0.08 s of the step, and that it was a real
vibration (its peak at least 20 % of the deflection's change). The total deflection
cannot settle that fast: a minimum-time 4 deg move at 20 N.m takes 0.074 s.

usage: test_lqr_vibration.py FLEXLAB CONFIG_DIR OUT_DIR
"""
import os, re, subprocess, sys

flexlab, config, out = sys.argv[1:4]
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
subprocess.run([flexlab, "run", "fig3_2_lqr_step", "--out", out, "--config-dir", config], check=True,
               stdout=subprocess.DEVNULL)
text = subprocess.run([sys.executable, os.path.join(root, "scripts/oscillatory_part"),
                       os.path.join(out, "fig3_2_lqr_step_nonlinear.csv")], check=True, capture_output=True,
                      text=True).stdout
print(text, end="")
rows = re.findall(r"(u\d+): oscillatory part peak (\S+) \(the deflection changes by up to (\S+)\); "
                  r"below 5 % of its peak from (\S+) s", text)
assert [r[0] for r in rows] == ["u7", "u17", "u24", "u25"], text
for sig, peak, change, after in rows:
    assert 0.03 <= float(after) <= 0.08, f"{sig}: below 5 % only {after} s after the step"
    assert float(peak) >= 0.2 * float(change), f"{sig}: oscillation {peak} is not a real part of {change}"
print("ch. 3: the oscillatory part is below 5 % of its peak 0.03 ... 0.08 s after the step (thesis: about 0.05 s)")
