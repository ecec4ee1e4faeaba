"""The report's desired waveforms (rebuilt from the job) have the engine's Fourier coefficients.

F_n = 2 c_n with c_n = (1/P) ∫_0^P f(t) e^{-j n ω t} dt (fourier.h). Waveforms and unevenly
sampled trajectories are integrated numerically from Trajectory.evaluate; evenly spaced samples
use the engine's DFT convention (t_k = k P / K), evaluated at those points.
"""

import json
import unittest

import numpy as np

import support
from modeshaper_report import waveforms
from modeshaper_report.reader import Node

GRID = 400_000  # midpoint rule: error ~ jump / GRID for the square wave's discontinuities


def coefficients(tr, period, harmonics):
    pts = tr.sample_points(period)
    if pts is not None and tr.times is None:
        t = pts[0]
        f = tr.evaluate(t, period)
        np.testing.assert_allclose(f, tr.samples, atol=1e-12)  # interpolant passes the samples
        w = np.ones_like(t) / len(t)
    else:
        t = (np.arange(GRID) + 0.5) * period / GRID
        f = tr.evaluate(t, period)
        w = np.full(GRID, 1.0 / GRID)
    n = np.arange(1, harmonics + 1)
    c = (w * f) @ np.exp(-1j * 2 * np.pi / period * np.outer(t, n))
    return 2.0 * c


class WaveformsMatchEngine(unittest.TestCase):
    def check(self, job, result):
        spec = Node(job["spec"], "/spec", "job")
        trajs = waveforms.read_trajectories(spec)
        r = Node(result["result"], "/result", "result")
        period, h = r.number("period"), r.integer("harmonics")
        engine = r.at("fourier").at("coefficients").complex_matrix(rows=len(trajs), cols=h)
        dc = r.at("fourier").at("dc_removed").vector(len(trajs))
        for i, tr in enumerate(trajs):
            with self.subTest(trajectory=tr.name):
                ours = coefficients(tr, period, h)
                scale = max(1.0, float(np.abs(engine[i]).max()))
                np.testing.assert_allclose(ours, engine[i], atol=2e-5 * scale, rtol=0)
                # The DC the engine removed is the mean of the same curve (for evenly spaced
                # samples, the mean of the samples, as the DFT convention has it).
                if tr.samples is not None and tr.times is None:
                    mean = tr.samples.mean()
                else:
                    t = (np.arange(GRID) + 0.5) * period / GRID
                    mean = tr.evaluate(t, period).mean()
                self.assertAlmostEqual(mean, dc[i], delta=2e-5 * max(1.0, abs(dc[i])))

    def test_fixture_coefficients_match_reconstructed_waveforms(self):
        job = json.loads((support.JOBS / "specify_waveforms.json").read_text())
        result = json.loads((support.FIXTURES / "specify_waveforms.result.json").read_text())
        kinds = {t.get("waveform") or ("uneven samples" if "times" in t else "even samples")
                 for t in job["spec"]["trajectories"]}
        self.assertEqual(kinds, {"square", "pulse", "sine", "triangle", "even samples", "uneven samples"})
        self.check(job, result)

    @unittest.skipIf(support.cli_path() is None, "no modeshaper CLI built (set MODESHAPER_CLI)")
    def test_live_engine_coefficients_match_reconstructed_waveforms(self):
        for name in ("specify_waveforms.json", "specify_mechanical.json"):
            with self.subTest(job=name), support.tempdir() as d:
                job_path = support.JOBS / name
                result = support.run_job(job_path, f"{d}/r.json")
                self.check(json.loads(job_path.read_text()), result)

    @unittest.skipIf(support.cli_path() is None, "no modeshaper CLI built (set MODESHAPER_CLI)")
    def test_example_jobs_coefficients_match(self):
        jobs = [p for p in sorted(support.EXAMPLES.glob("*.json"))
                if json.loads(p.read_text()).get("kind") == "specify"]
        self.assertTrue(jobs, "no specify examples in schemas/examples")
        for job_path in jobs:
            with self.subTest(job=job_path.name), support.tempdir() as d:
                result = support.run_job(job_path, f"{d}/r.json")
                job = json.loads(job_path.read_text())
                spec = Node(job["spec"], "/spec", "job")
                r = Node(result["result"], "/result", "result")
                trajs = waveforms.read_trajectories(spec)
                engine = r.at("fourier").at("coefficients").complex_matrix(rows=len(trajs))
                for i, tr in enumerate(trajs):
                    ours = coefficients(tr, r.number("period"), r.integer("harmonics"))
                    np.testing.assert_allclose(ours, engine[i], atol=2e-5 * max(1.0, np.abs(engine[i]).max()))


class StateLayout(unittest.TestCase):
    def layout(self, completion, n=3):
        spec = {"trajectories": [{}] * n}
        if completion is not None:
            spec["completion"] = completion
        return waveforms.state_layout(Node(spec, "/spec", "job"), n)

    def test_mechanical_velocity_first_puts_velocities_before_positions(self):
        self.assertEqual(self.layout("mechanical", 2),
                         [("velocity", 0), ("velocity", 1), ("specified", 0), ("specified", 1)])

    def test_mechanical_position_first_puts_positions_first(self):
        self.assertEqual(self.layout({"type": "mechanical", "order": "position_first"}, 2),
                         [("specified", 0), ("specified", 1), ("velocity", 0), ("velocity", 1)])

    def test_general_completion_appends_derived_states(self):
        c = {"type": "general", "a21": {"rows": 2, "cols": 1, "data": [1, 2]},
             "a22": {"rows": 2, "cols": 2, "data": [0, 1, 1, 0]}}
        self.assertEqual(self.layout(c, 1), [("specified", 0), ("derived", 0), ("derived", 1)])


if __name__ == "__main__":
    unittest.main()
