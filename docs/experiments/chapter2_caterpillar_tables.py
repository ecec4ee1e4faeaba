#!/usr/bin/python3
"""Regenerates the tables of docs/experiments/chapter2_caterpillar.md through the CLI.

usage: /usr/bin/python3 docs/experiments/chapter2_caterpillar_tables.py [CLI]
CLI defaults to $MODESHAPER_CLI or build/clients/cli/modeshaper. Synthetic crawl defaults
(354 frames at 100 Hz, Appendix A model, 13 joint markers), seed 1, mode "both".
"""
import json
import os
import subprocess
import sys

CLI = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("MODESHAPER_CLI", "build/clients/cli/modeshaper")


def run(marker_noise=0.0, self_stress=0.0):
    job = {"kind": "inverse_dynamics",
           "spec": {"trial": {"synthetic": {"marker_noise": marker_noise, "self_stress": self_stress}},
                    "inverse_dynamics": {"mode": "both"}, "output": {"series": False}},
           "options": {"seed": 1}}
    out = subprocess.run([CLI, "run", "-", "--compact"], input=json.dumps(job), capture_output=True, text=True,
                         check=True).stdout
    r = json.loads(out)
    assert r["status"] == "ok", r
    return r["result"]


def rho(d, axis):
    vals = [c[axis] for c in d["correlation"] if c[axis] is not None]
    return f"{sum(vals) / len(vals):.4f} ({min(vals):.4f})"


def m(v):
    return f"{v:.3g} m" if v >= 1e-3 or v == 0 else (f"{v * 1e6:.3g} µm" if v >= 1e-7 else f"{v:.2g} m")


print("| marker noise σ | joint RMS | joint max | max angle err | ρ vertical | ρ horizontal | IK converged |")
print("| --- | --- | --- | --- | --- | --- | --- |")
dyn_rows = []
for sigma in (0, 1e-5, 5e-5, 1e-4, 2e-4, 5e-4):
    r = run(sigma)
    s, qs, dy = r["synthetic"], r["inverse_dynamics"][0], r["inverse_dynamics"][1]
    conv = r["inverse_kinematics"]["status_counts"].get("converged", 0)
    ratio = f" ({s['rms_joint_error'] / sigma:.2f} σ / {s['max_joint_error'] / sigma:.2f} σ)" if sigma else ""
    print(f"| {sigma * 1e6:g} µm | {m(s['rms_joint_error'])} | {m(s['max_joint_error'])}{ratio} | "
          f"{s['max_angle_error']:.3g} rad | {rho(qs, 'y')} | {rho(qs, 'x')} | {conv}/{r['frames']} |")
    q = r["quasi_static_test"]
    dyn_rows.append(f"| {sigma * 1e6:g} µm | {q['correlation_change_percent']['y']:+.4f} % | "
                    f"{q['correlation_change_percent']['x']:+.4f} % | {100 * q['max_inertial_fraction']['x']:.3f} % | "
                    f"{100 * q['max_inertial_fraction']['y']:.3f} % | {100 * dy['inertial_fraction']['largest_link']:.3f} % | "
                    f"{rho(dy, 'y')} | {rho(dy, 'x')} |")
print()
print("| marker noise σ | Δρ vertical | Δρ horizontal | max Σ M a_x / BW | max Σ M a_y / BW | largest single link "
      "| dynamic ρ vertical | dynamic ρ horizontal |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
print("\n".join(dyn_rows))
print()
print("| self_stress τ | ρ vertical mean (worst) | ρ horizontal mean (worst) |")
print("| --- | --- | --- |")
for tau in (0, 0.25, 0.5):
    qs = run(0.0, tau)["inverse_dynamics"][0]
    print(f"| {tau:g} | {rho(qs, 'y')} | {rho(qs, 'x')} |")
