"""The committed result fixtures still have the structure the engine produces today.

Each tests/jobs/NAME.json is run through the CLI and compared with fixtures/NAME.result.json:
the same keys at every level, the same value types, the same array lengths and matrix shapes.
Numbers may differ (wall time, engine refinements). Regenerate with regenerate_fixtures.py.
optimize_format_sample.result.json has no job: it is written by hand in the format of
engine/src/optimize/optimize_kind.cc to hold every Table III outcome (met, not met, timed out or
diverged) in one result; optimize_pendulum_strict_ipopt.result.json is a real Monte Carlo run.
"""

import json
import unittest

import support

VOLATILE = {"wall_time_s", "engine_version", "job_hash"}


def structure_diff(a, b, path=""):
    """The first structural difference between two JSON values, or None."""
    if isinstance(a, bool) or isinstance(b, bool):
        return None if type(a) is type(b) else f"{path}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return None
    if type(a) is not type(b):
        return f"{path}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        if set(a) != set(b):
            return f"{path}: keys {sorted(set(a) ^ set(b))} in only one of them"
        for k in sorted(a):
            if k in VOLATILE:
                continue
            d = structure_diff(a[k], b[k], f"{path}/{k}")
            if d:
                return d
    elif isinstance(a, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} vs {len(b)} entries"
        for i, (x, y) in enumerate(zip(a, b)):
            d = structure_diff(x, y, f"{path}/{i}")
            if d:
                return d
    return None


class StructureDiff(unittest.TestCase):
    def test_detects_shape_key_and_type_changes(self):
        self.assertIsNone(structure_diff({"a": [1, 2.5], "wall_time_s": 1}, {"a": [3, 4], "wall_time_s": 2}))
        self.assertIn("/a: 2 vs 3", structure_diff({"a": [1, 2]}, {"a": [1, 2, 3]}))
        self.assertIn("['b']", structure_diff({"a": 1}, {"a": 1, "b": 2}))
        self.assertIn("/a: float vs str", structure_diff({"a": 1.0}, {"a": "1"}))
        self.assertIn("bool", structure_diff({"a": True}, {"a": 1}))


@unittest.skipIf(support.cli_path() is None, "no modeshaper CLI built (set MODESHAPER_CLI)")
class FixturesMatchEngine(unittest.TestCase):
    def test_every_job_has_a_fixture_with_the_engines_structure(self):
        jobs = sorted(support.JOBS.glob("*.json"))
        self.assertTrue(jobs)
        for job in jobs:
            with self.subTest(job=job.name), support.tempdir() as d:
                fixture = support.FIXTURES / f"{job.stem}.result.json"
                self.assertTrue(fixture.is_file(), f"{fixture} missing: run tests/regenerate_fixtures.py")
                support.skip_unless_cli_knows(self, json.loads(job.read_text())["kind"])
                live = support.run_job(job, f"{d}/r.json")
                diff = structure_diff(json.loads(fixture.read_text()), live)
                self.assertIsNone(diff, f"{fixture.name} is stale ({diff}): run tests/regenerate_fixtures.py")


if __name__ == "__main__":
    unittest.main()
