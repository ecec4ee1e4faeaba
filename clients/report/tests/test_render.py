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


    def test_factorize_draws_desired_and_achieved_eigenstates(self):
        out, m = self.render("factorize_three_mass")
        names = [f["name"] for f in m["figures"]]
        self.assertEqual(names, ["factorize_response", "factorize_eigenvectors", "factorize_eigenvalues",
                                 "factorize_convergence"])
        self.assertEqual(m["figures"][0]["height_px"], style.height_px(6))
        svg = (Path(out) / "factorize_response.svg").read_text()
        self.assertIn("desired eigenstates", svg)
        self.assertIn("x3_dot", svg)

    def test_realize_compares_target_and_realised_matrix(self):
        out, m = self.render("realize_three_mass")
        self.assertEqual([f["name"] for f in m["figures"]], ["realize_a_tilde", "realize_eigenvalues",
                                                            "realize_design"])
        self.assertIn("realised − target", (Path(out) / "realize_a_tilde.svg").read_text())
        self.assertIn("Physical parameters and gains", (Path(out) / "index.html").read_text())

    def test_inverse_dynamics_draws_figures_11_to_14(self):
        out, m = self.render("inverse_dynamics_crawl")
        names = {f["name"] for f in m["figures"]}
        self.assertEqual(names, {"inverse_dynamics_correlation", "inverse_dynamics_vertical_dynamic",
                                 "inverse_dynamics_horizontal_dynamic", "inverse_dynamics_internal_dynamic",
                                 "inverse_dynamics_internal_map_dynamic", "inverse_dynamics_thoracic_dynamic"})
        self.assertIn("lift-off", (Path(out) / "inverse_dynamics_internal_dynamic.svg").read_text())

    def test_optimize_format_sample_draws_figures_30_31_and_table_3(self):
        out, m = self.render("optimize_format_sample", with_job=False)
        self.assertEqual([f["name"] for f in m["figures"]],
                         ["optimize_eigenvalues", "optimize_eigenvectors", "optimize_jcomp"])
        table = next(t for t in m["tables"] if t["caption"].endswith("(Table III)"))
        met, not_met, failed, trials = table["rows"]
        self.assertAlmostEqual(met[1], 75.0)      # 9 of 12 converged with phi met
        self.assertAlmostEqual(not_met[1], 100 / 12)
        self.assertAlmostEqual(failed[1], 200 / 12)
        self.assertEqual(trials[1], 12)

    def test_real_optimize_monte_carlo_result_draws_figures_30_31_and_table_3(self):
        out, m = self.render("optimize_pendulum_strict_ipopt")
        self.assertEqual([f["name"] for f in m["figures"]],
                         ["optimize_eigenvalues", "optimize_eigenvectors", "optimize_jcomp"])
        doc = json.loads((support.FIXTURES / "optimize_pendulum_strict_ipopt.result.json").read_text())
        trials = doc["result"]["trials"]
        self.assertEqual(len(trials), doc["result"]["summary"]["trials"])
        table = next(t for t in m["tables"] if t["caption"].endswith("(Table III)"))
        met = sum(1 for t in trials if t["status"] == "converged" and t["phi_met"])
        self.assertAlmostEqual(table["rows"][0][1], 100.0 * met / len(trials))
        self.assertEqual(table["rows"][3][1], len(trials))
        svg = (Path(out) / "optimize_eigenvalues.svg").read_text()
        self.assertIn(f"φ = {doc['result']['phi']:.4g} 1/s", svg)
        self.assertIn("theta1_dot", (Path(out) / "optimize_eigenvectors.svg").read_text())

    def test_several_optimize_results_are_compared_on_one_page(self):
        d = support.tempdir()
        self.addCleanup(d.cleanup)
        base = json.loads((support.FIXTURES / "optimize_format_sample.result.json").read_text())
        paths = []
        for k, (form, backend) in enumerate([("strict", "ipopt"), ("relaxed", "ipopt"), ("strict", "pattern_search")]):
            doc = json.loads(json.dumps(base))
            doc["result"]["formulation"], doc["result"]["backend"] = form, backend
            for t in doc["result"]["trials"]:
                t["j_comp"] = None if t["j_comp"] is None else t["j_comp"] * (k + 1) ** 2
            paths.append(Path(d.name) / f"{form}_{backend}.json")
            paths[-1].write_text(json.dumps(doc))
        proc = support.subprocess.run([support.PYTHON, str(support.TOOL), *map(str, paths), "--out", f"{d.name}/study"],
                                      capture_output=True, text=True, timeout=600)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(len(proc.stdout.split()), 4)
        m = support.check_report(self, f"{d.name}/study")
        self.assertEqual([f["name"] for f in m["figures"]], ["study_jcomp"])
        page = (Path(d.name) / "study" / "index.html").read_text()
        for p in paths:
            self.assertIn(f"{p.stem}/index.html", page)
            support.check_report(self, Path(d.name) / "study" / p.stem)
        self.assertIn("relaxed / ipopt", (Path(d.name) / "study" / "study_jcomp.svg").read_text())

    def test_shapeability_draws_rows_and_the_study_tabulates_delta_per_actuator_set(self):
        out, m = self.render("shapeability_three_mass")
        self.assertEqual([f["name"] for f in m["figures"]], ["shapeability_rows"])
        d = support.tempdir()
        self.addCleanup(d.cleanup)
        paths, jobs = [], []
        for k, actuated in enumerate([[1, 3], [1, 2, 3]]):
            doc = json.loads((support.FIXTURES / "shapeability_three_mass.result.json").read_text())
            doc["result"]["delta"] = 2 + k
            paths.append(Path(d.name) / f"set{k + 1}.json")
            paths[-1].write_text(json.dumps(doc))
            jobs += ["--job", str(Path(d.name) / f"job{k + 1}.json")]
            Path(jobs[-1]).write_text(json.dumps({"kind": "shapeability", "spec": {
                "model": {"type": "mass_chain", "masses": 3, "actuated": actuated}}}))
        proc = support.subprocess.run([support.PYTHON, str(support.TOOL), *map(str, paths), "--out", f"{d.name}/study",
                                       *jobs], capture_output=True, text=True, timeout=600)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        manifest = json.loads((Path(d.name) / "study" / "manifest.json").read_text())
        table = next(t for t in manifest["tables"] if t["caption"].startswith("Degree of shapeability"))
        self.assertEqual([(r[1], r[2]) for r in table["rows"]],
                         [("mass_chain: actuated 1, 3 of 3", 2), ("mass_chain: actuated 1, 2, 3 of 3", 3)])

    def test_every_kind_with_a_report_has_a_fixture(self):
        kinds_with_fixture = {json.loads(p.read_text())["kind"] for p in support.FIXTURES.glob("*.result.json")}
        self.assertEqual(set(kinds.known_kinds()) - kinds_with_fixture, set())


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
                support.skip_unless_cli_knows(self, kind)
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
