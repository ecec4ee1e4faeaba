"""Bad input gets one clear line naming the file, the field and the rule, never a traceback."""

import copy
import json
import unittest
from pathlib import Path

import support

BAD_RESULT, USAGE = 1, 2


class RejectsBadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.good = json.loads((support.FIXTURES / "specify_waveforms.result.json").read_text())
        cls.sim = json.loads((support.FIXTURES / "simulate_three_mass.result.json").read_text())

    def run_tool(self, doc, job=None, raw=None):
        d = support.tempdir()
        self.addCleanup(d.cleanup)
        path = Path(d.name) / "result.json"
        path.write_text(raw if raw is not None else json.dumps(doc))
        job_path = None
        if job is not None:
            job_path = Path(d.name) / "job.json"
            job_path.write_text(json.dumps(job))
        return support.render(path, Path(d.name) / "out", job_path)

    def assert_rejected(self, proc, code, *fragments):
        self.assertEqual(proc.returncode, code, proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertTrue(proc.stderr.startswith("modeshaper-report: "), proc.stderr)
        for f in fragments:
            self.assertIn(f, proc.stderr)
        self.assertEqual(proc.stdout, "")

    def test_invalid_json_names_line_and_column(self):
        self.assert_rejected(self.run_tool(None, raw='{"kind": "specify",'), BAD_RESULT, "not valid JSON", "line 1")

    def test_failed_job_reports_the_engines_error(self):
        doc = {"status": "error", "kind": "specify",
               "error": {"code": "invalid_spec", "message": "/spec/period = -1: must be > 0", "path": "/spec/period"}}
        self.assert_rejected(self.run_tool(doc), BAD_RESULT, "job failed", "invalid_spec", "/spec/period = -1")

    def test_unknown_kind_lists_the_known_ones(self):
        doc = copy.deepcopy(self.good)
        doc["kind"] = "teleport"
        self.assert_rejected(self.run_tool(doc), BAD_RESULT, "at /kind", "'teleport'", "specify", "simulate")

    def test_missing_field_is_named_by_pointer(self):
        doc = copy.deepcopy(self.good)
        del doc["result"]["eigenvectors"]
        self.assert_rejected(self.run_tool(doc), BAD_RESULT, "at /result", "missing required field 'eigenvectors'")

    def test_matrix_with_wrong_data_length(self):
        doc = copy.deepcopy(self.good)
        doc["result"]["simulation"]["samples"]["states"]["data"].pop()
        self.assert_rejected(self.run_tool(doc), BAD_RESULT, "/result/simulation/samples/states/data", "rows * cols")

    def test_non_numeric_sample(self):
        doc = copy.deepcopy(self.sim)
        doc["result"]["samples"]["times"][3] = "soon"
        self.assert_rejected(self.run_tool(doc), BAD_RESULT, "/result/samples/times/3", "finite number")

    def test_status_must_be_ok_or_error(self):
        doc = copy.deepcopy(self.good)
        doc["status"] = "maybe"
        self.assert_rejected(self.run_tool(doc), BAD_RESULT, "at /status", "'maybe'")

    def test_top_level_must_be_an_object(self):
        self.assert_rejected(self.run_tool([1, 2, 3]), BAD_RESULT, "expected a modeshaper result object")

    def test_job_of_another_kind_is_refused(self):
        job = json.loads((support.JOBS / "simulate_three_mass.json").read_text())
        self.assert_rejected(self.run_tool(self.good, job), BAD_RESULT, "job.json at /kind", "'simulate'", "'specify'")

    def test_job_that_did_not_produce_the_result_is_refused(self):
        job = json.loads((support.JOBS / "specify_waveforms.json").read_text())
        job["spec"]["trajectories"].pop()
        self.assert_rejected(self.run_tool(self.good, job), BAD_RESULT, "/spec/trajectories", "has 7 trajectories")
        job = json.loads((support.JOBS / "specify_waveforms.json").read_text())
        job["spec"]["period"] = 5.0
        self.assert_rejected(self.run_tool(self.good, job), BAD_RESULT, "/spec/period", "not the job")

    def test_bad_waveform_in_job(self):
        job = json.loads((support.JOBS / "specify_waveforms.json").read_text())
        job["spec"]["trajectories"][2]["waveform"] = "zigzag"
        self.assert_rejected(self.run_tool(self.good, job), BAD_RESULT, "/spec/trajectories/2/waveform", "'zigzag'")

    def test_missing_result_file_is_a_usage_error(self):
        proc = support.render("/nonexistent/result.json", "/tmp/unused-report-dir")
        self.assert_rejected(proc, USAGE, "cannot read result /nonexistent/result.json")

    def test_missing_out_is_a_usage_error(self):
        proc = support.subprocess.run([support.PYTHON, str(support.TOOL), "r.json"], capture_output=True, text=True)
        self.assertEqual(proc.returncode, USAGE)
        self.assertIn("--out", proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)


if __name__ == "__main__":
    unittest.main()
