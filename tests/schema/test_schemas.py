"""Schema conformance: every example job and every real engine result against its schema.

Run with /usr/bin/python3 (Debian's python3-jsonschema). The CLI is taken from $MODESHAPER_CLI
or build/clients/cli/modeshaper.
"""
import json
import os
import pathlib
import subprocess
import sys
import unittest

import jsonschema

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCHEMAS = ROOT / "schemas"
CLI = os.environ.get("MODESHAPER_CLI", str(ROOT / "build" / "clients" / "cli" / "modeshaper"))
BASE = "https://modeshaper.invalid/schemas/"


def load_store():
    store = {}
    for path in SCHEMAS.glob("*.schema.json"):
        schema = json.loads(path.read_text())
        jsonschema.Draft202012Validator.check_schema(schema)
        store[schema.get("$id", BASE + path.name)] = schema
    return store


STORE = load_store()


def validator(name, fragment=""):
    schema = STORE[BASE + name]
    resolver = jsonschema.RefResolver(base_uri=BASE + name, referrer=schema, store=STORE)
    if fragment:
        schema = {"$ref": BASE + name + fragment}
    return jsonschema.Draft202012Validator(schema, resolver=resolver,
                                           format_checker=jsonschema.FormatChecker())


def run_cli(*args, stdin=None):
    proc = subprocess.run([CLI, *args], input=stdin, capture_output=True, text=True, timeout=600)
    return proc.returncode, proc.stdout, proc.stderr


def kinds():
    code, out, err = run_cli("kinds")
    assert code == 0, err
    return [line.split("\t")[0] for line in out.splitlines() if line.strip()]


def examples():
    return sorted((SCHEMAS / "examples").glob("*.json"))


class SchemaConformance(unittest.TestCase):
    def test_every_kind_has_spec_and_result_schemas_and_an_example(self):
        for kind in kinds():
            with self.subTest(kind=kind):
                self.assertIn(BASE + f"{kind}.spec.schema.json", STORE)
                self.assertIn(BASE + f"{kind}.result.schema.json", STORE)
                self.assertTrue(any(p.name.startswith(kind + "_") for p in examples()),
                                f"no schemas/examples/{kind}_*.json")

    def test_examples_and_their_real_results_conform(self):
        envelope = validator("common.schema.json", "#/$defs/result_envelope")
        options = validator("common.schema.json", "#/$defs/options")
        for path in examples():
            job = json.loads(path.read_text())
            kind = job["kind"]
            with self.subTest(example=path.name):
                validator(f"{kind}.spec.schema.json").validate(job["spec"])
                options.validate(job.get("options", {}))
                code, out, err = run_cli("run", str(path), "--compact")
                self.assertEqual(code, 0, f"{path.name}: {out[:2000]} {err[:2000]}")
                result = json.loads(out)
                envelope.validate(result)
                self.assertEqual(result["status"], "ok")
                validator(f"{kind}.result.schema.json").validate(result["result"])
                # Regression: `summary` aborted on a kind whose summary is an object (optimize).
                code, text, err = run_cli("summary", "-", stdin=out)
                self.assertEqual(code, 0, f"summary of {path.name}: {err[:2000]}")
                self.assertIn(f"{kind}: ok", text)

    def test_error_results_conform_to_the_envelope(self):
        envelope = validator("common.schema.json", "#/$defs/result_envelope")
        bad_jobs = ['{"kind": "specify", "spec": {"period": -1, "trajectories": []}}',
                    '{"kind": "nonsense", "spec": {}}',
                    '{"kind": ',
                    '[1, 2]']
        for text in bad_jobs:
            with self.subTest(job=text):
                code, out, err = run_cli("run", "-", "--compact", stdin=text)
                self.assertEqual(code, 1, err)
                result = json.loads(out)
                envelope.validate(result)
                self.assertEqual(result["status"], "error")

    def test_schemas_reject_what_the_engine_rejects(self):
        spec = validator("specify.spec.schema.json")
        job = json.loads((SCHEMAS / "examples" / "specify_cavity.json").read_text())
        job["spec"]["trajectories"][0]["waveform"] = "sawtooth"
        with self.assertRaises(jsonschema.ValidationError):
            spec.validate(job["spec"])
        code, out, _ = run_cli("validate", "-", stdin=json.dumps(job))
        self.assertEqual(code, 1)
        self.assertEqual(json.loads(out)["error"]["path"], "/spec/trajectories/0/waveform")


if __name__ == "__main__":
    unittest.main(verbosity=2)
