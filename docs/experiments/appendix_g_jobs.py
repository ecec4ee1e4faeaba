#!/usr/bin/python3
"""Appendix G Table V (J1 column) and Figures 37-38 (J1-J2 fronts) for the three-link pendulum.

Writes the job files into docs/experiments/jobs/, runs them with the CLI
(build-shape/clients/cli/modeshaper run JOB.json, override with MODESHAPER_CLI) and prints the
markdown tables of docs/experiments/appendix_g_table_v.md.

  appendix_g_jobs.py write            # only (re)write the jobs
  appendix_g_jobs.py run [NAME...]    # run the jobs (all, or those named), results next to them;
                                      # fronts_loose is seeded from fronts_tight's result
  appendix_g_jobs.py tables           # print the tables from the results
"""
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
JOBS = os.path.join(HERE, "jobs")
ROOT = os.path.dirname(os.path.dirname(HERE))
CLI = os.environ.get("MODESHAPER_CLI", os.path.join(ROOT, "build-shape", "clients", "cli", "modeshaper"))

# Joint torques removed from the constrained end (joint 1, at the ground, first).
SETS = [[], [3], [2, 3], [1, 2, 3]]
FRONT_PHIS = [0.0, -0.1, -0.2, -0.3, -0.4, -0.5, -0.6, -0.7, -0.8, -1.0, -1.2]


def optimize_spec(preset, lag=False, backend=None):
    # Appendix G: lambda = -0.1 + (pi/2) j (sign as in ch. VI, see the doc), theta2 a quarter
    # cycle and theta3 an eighth from theta1 in the thesis' phase convention of eq. 100
    # (eq. 126: x_s = [1, j, (1 + j)/sqrt 2]); velocities lambda * x_s (eq. 101).
    # lag=True takes "lags" literally for e^{lambda t}: x_s = [1, -j, (1 - j)/sqrt 2].
    r = math.sqrt(0.5)
    s = -1 if lag else 1
    return {
        "model": {"type": "pendulum_chain", "links": 3, "actuated": [], "actuation": "joint"},
        "targets": [{"eigenvalue": [-0.1, math.pi / 2], "positions": [[1, 0], [0, s], [r, s * r]]}],
        "phi": -0.2,
        "formulation": "strict",
        "norm": "frobenius",
        # MATLAB's poll without a search step: the pattern-search defaults the recorded results
        # (jobs/*.result.json) ran with, before conforming MADS and the model search (13 Dec 2026).
        "backend": backend or {"name": "pattern_search", "poll": "gps_2n", "search": "none", "barrier": "progressive"},
        "bounds": {"preset": preset},
    }


def jobs():
    out = {}
    for preset in ("loose", "tight"):
        out["table_v_" + preset] = {
            "kind": "pareto",
            "spec": {"optimize": optimize_spec(preset), "actuator_sets": SETS, "phi": [0.0],
                     "first_random_starts": 100, "polish_rounds": 3},
            "options": {"seed": 1, "threads": 2},
        }
        out["table_v_lag_" + preset] = {
            "kind": "pareto",
            "spec": {"optimize": optimize_spec(preset, lag=True), "actuator_sets": SETS, "phi": [0.0],
                     "first_random_starts": 100, "polish_rounds": 3},
            "options": {"seed": 1, "threads": 2},
        }
        # The other reading of "removed from the constrained end": the torques nearest the ground
        # are kept ({1}, {1, 2}), the free end's go first.
        out["table_v_base_" + preset] = {
            "kind": "pareto",
            "spec": {"optimize": optimize_spec(preset), "actuator_sets": [[], [1], [1, 2], [1, 2, 3]], "phi": [0.0],
                     "first_random_starts": 100, "polish_rounds": 3},
            "options": {"seed": 1, "threads": 2},
        }
        # Cross-check with exact gradients (Ipopt, one solve at a time), both target readings.
        for variant, lag in (("", False), ("lag_", True)):
            out["table_v_%sipopt_%s" % (variant, preset)] = {
                "kind": "pareto",
                "spec": {"optimize": optimize_spec(preset, lag=lag, backend={"name": "ipopt"}),
                         "actuator_sets": SETS, "phi": [0.0], "first_random_starts": 50, "polish_rounds": 2},
                "options": {"seed": 1, "threads": 1},
            }
        out["fronts_" + preset] = {
            "kind": "pareto",
            "spec": {"optimize": optimize_spec(preset), "actuator_sets": SETS[1:], "phi": FRONT_PHIS,
                     "first_random_starts": 24, "restarts_per_point": 8, "polish_rounds": 2},
            "options": {"seed": 2, "threads": 2},
        }
    # The tight box lies inside the loose one (same lower bounds): the loose run also starts from
    # every tight design, so its fronts are never above the tight ones.
    tight = os.path.join(JOBS, "fronts_tight.result.json")
    if os.path.exists(tight) and os.path.getsize(tight) > 0:
        seeds = []
        for k, f in enumerate(json.load(open(tight))["result"]["fronts"]):
            for p in f["points"]:
                seeds.append({"front": k, "phi": p["phi"], "parameters": p["parameters"]})
        out["fronts_loose"]["spec"]["seeds"] = seeds
    return out


def write():
    os.makedirs(JOBS, exist_ok=True)
    for name, job in jobs().items():
        with open(os.path.join(JOBS, name + ".json"), "w") as f:
            json.dump(job, f, indent=1)
            f.write("\n")


def run(names):
    for name in names or sorted(jobs(), key=lambda n: n == "fronts_loose"):  # after fronts_tight
        write()
        job = os.path.join(JOBS, name + ".json")
        res = os.path.join(JOBS, name + ".result.json")
        with open(res, "w") as f:
            subprocess.run(["nice", CLI, "run", job], stdout=f, check=True)
        d = json.load(open(res))
        print(name, d["status"], "%.1f s" % d.get("wall_time_s", 0), file=sys.stderr)


def load(name):
    return json.load(open(os.path.join(JOBS, name + ".result.json")))["result"]


def g(v, digits=3):
    return "-" if v is None else ("%.*g" % (digits, v))


def tables():
    thesis = {"loose": [0.032, 0, 0, 0], "tight": [0.84, 0.11, 0.036, 0]}
    print("| actuators (joints) | preset | thesis J1 | best J1 | from | J2 at best | median J1 of the random starts | random starts | phi met (random) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for variant in ("", "lag_", "ipopt_", "lag_ipopt_", "base_"):
        for preset in ("loose", "tight"):
            if not os.path.exists(os.path.join(JOBS, "table_v_%s%s.result.json" % (variant, preset))):
                continue
            r = load("table_v_%s%s" % (variant, preset))
            for k, f in enumerate(r["fronts"]):
                p = f["points"][0]
                print("| %d %s | %s%s | %s | %s | %s | %s | %s | %d | %.0f %% |" % (
                    len(f["actuated"]), json.dumps(f["actuated"]), preset, {"": "", "lag_": " (lag)", "ipopt_": ", Ipopt", "lag_ipopt_": " (lag), Ipopt", "base_": " (base kept)"}[variant],
                    g(thesis[preset][k]), g(p["j1"]), p["source"], g(p["j2"]), g(p["random_j1_median"]),
                    p["random_starts"], 100 * p["random_phi_met_fraction"]))
    for preset in ("loose", "tight"):
        r = load("fronts_" + preset)
        print()
        print("%s bounds: J1 per phi (J2 reached in parentheses)" % preset)
        print()
        print("| phi | " + " | ".join("%d torques %s" % (len(f["actuated"]), json.dumps(f["actuated"])) for f in r["fronts"]) + " |")
        print("| --- |" + " --- |" * len(r["fronts"]))
        for i, phi in enumerate(r["fronts"][0]["points"]):
            cells = []
            for f in r["fronts"]:
                p = f["points"][i]
                cells.append("%s (%s)%s" % (g(p["j1"]), g(p["j2"], 2), "" if p["phi_met"] else " not met"))
            print("| %g | %s |" % (phi["phi"], " | ".join(cells)))
        print()
        print("monotone violation per front:", [f["monotone_violation"] for f in r["fronts"]],
              "nesting:", [(n["smaller"], n["larger"], n["holds"]) for n in r["nesting"]])


if __name__ == "__main__":
    cmd = sys.argv[1] if len(sys.argv) > 1 else "tables"
    if cmd == "write":
        write()
    elif cmd == "run":
        write()
        run(sys.argv[2:])
    else:
        tables()
