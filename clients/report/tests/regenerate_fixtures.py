#!/usr/bin/python3
"""Rewrites tests/fixtures/NAME.result.json by running every tests/jobs/NAME.json with the CLI.

Run after an engine change that alters a result's structure; test_fixtures.py fails until then.
"""
import json
import sys

import support


def main():
    if support.cli_path() is None:
        sys.exit("no modeshaper CLI: build it (ninja -C build-... modeshaper_cli) or set MODESHAPER_CLI")
    support.FIXTURES.mkdir(exist_ok=True)
    known = support.cli_kinds()
    for job in sorted(support.JOBS.glob("*.json")):
        kind = json.loads(job.read_text())["kind"]
        if kind not in known:
            print(f"skipped {job.name}: the CLI {support.cli_path()} does not know kind {kind!r}", file=sys.stderr)
            continue
        out = support.FIXTURES / (job.stem + ".result.json")
        support.run_job(job, out)
        print(out)


if __name__ == "__main__":
    main()
