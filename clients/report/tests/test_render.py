"""Every kind renders from real results: files exist at the standard pixel size, are not blank,
and index.html embeds and links every figure."""

import json
import unittest
from pathlib import Path

import support
from modeshaper_report import kinds, style


def rows_height(panels):
    return style.height_px(panels)


class RendersCommittedFixtures(unittest.TestCase):
    """From the committed results in tests/fixtures (test_fixtures.py keeps them current)."""

    def render(self, name, with_job=True):
        d = support.tempdir()
        self.addCleanup(d.cleanup)
        job = support.JOBS / f"{name}.json" if with_job else None
        proc = support.render(support.FIXTURES / f"{name}.result.json", d.name, job)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(Path(proc.stdout.strip()), Path(d.name) / "index.html")
        self.assertEqual(proc.stderr, "")
        return d.name, support.check_report(self, d.name)

    def test_specify_with_every_waveform_draws_desired_fourier_response_and_forcing(self):
        out, m = self.render("specify_waveforms")
        sizes = {f["name"]: (f["width_px"], f["height_px"]) for f in m["figures"]}
        # 8 trajectories, one panel each (Figs. 18-19 and 21), 8 inputs in the forcing figure
        for name in ("specify_desired", "specify_comparison", "specify_response", "specify_forcing"):
            self.assertEqual(sizes[name], (style.WIDTH_PX, rows_height(8)), name)
        self.assertIn("specify_eigenvalues", sizes)
        self.assertIn("specify_response_inputs", sizes)
        page = (Path(out) / "index.html").read_text()
        for label in ("square", "pulse", "uneven samples", "Fidelity per state", "Forcing per harmonic"):
            self.assertIn(label, page)
        self.assertNotIn("pass the job with --job", page)

    def test_specify_mechanical_names_velocity_states_and_splits_nothing(self):
        out, m = self.render("specify_mechanical")
        page = (Path(out) / "index.html").read_text()
        self.assertIn("x1_dot", page)
        forcing = next(f for f in m["figures"] if f["name"] == "specify_forcing")
        self.assertEqual(forcing["height_px"], rows_height(2))  # inputs on states 1 and 3 only
        desired = next(f for f in m["figures"] if f["name"] == "specify_desired")
        self.assertEqual(desired["height_px"], rows_height(6))

    def test_specify_without_job_still_renders_and_says_what_is_missing(self):
        out, m = self.render("specify_waveforms", with_job=False)
        self.assertTrue(any("--job" in n for n in m["notes"]))

    def test_simulate_draws_response_and_reference_with_model_units(self):
        out, m = self.render("simulate_three_mass")
        names = [f["name"] for f in m["figures"]]
        self.assertEqual(names, ["simulate_response", "simulate_response_inputs", "simulate_comparison"])
        page = (Path(out) / "index.html").read_text()
        self.assertIn("desired (job reference)", (Path(out) / "simulate_comparison.svg").read_text())
        self.assertIn("x2_dot [m/s]", (Path(out) / "simulate_response.svg").read_text())
        self.assertIn("Model parameters", page)


@unittest.skipIf(support.cli_path() is None, "no modeshaper CLI built (set MODESHAPER_CLI)")
class RendersExampleJobs(unittest.TestCase):
    """Runs every schemas/examples job through the CLI and renders its result with --job."""

    def test_every_example_job_renders(self):
        examples = sorted(support.EXAMPLES.glob("*.json"))
        self.assertTrue(examples, "no example jobs in schemas/examples")
        for job in examples:
            kind = json.loads(job.read_text()).get("kind")
            with self.subTest(example=job.name, kind=kind), support.tempdir() as d:
                self.assertIn(kind, kinds.known_kinds(), f"no report for kind {kind!r} (issue 8)")
                support.run_job(job, f"{d}/result.json")
                proc = support.render(f"{d}/result.json", f"{d}/report", job)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                support.check_report(self, f"{d}/report")

    def test_cavity_example_matches_the_thesis_layout(self):
        job = support.EXAMPLES / "specify_cavity.json"
        with support.tempdir() as d:
            support.run_job(job, f"{d}/result.json")
            proc = support.render(f"{d}/result.json", f"{d}/report", job)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            m = support.check_report(self, f"{d}/report", ["specify_desired", "specify_comparison",
                                                           "specify_response", "specify_forcing",
                                                           "specify_eigenvalues"])
            six = rows_height(6)
            for f in m["figures"]:
                if f["name"] in ("specify_desired", "specify_comparison", "specify_response", "specify_forcing"):
                    self.assertEqual(f["height_px"], six, f["name"])


if __name__ == "__main__":
    unittest.main()
