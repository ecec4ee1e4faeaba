"""modeshaper-report RESULT.json --out DIR [--job JOB.json]

Writes DIR/index.html (one self-contained page, PNGs embedded as data URIs), every figure as
DIR/NAME.png and DIR/NAME.svg, and DIR/manifest.json; prints the page's path.
Exit codes as the modeshaper CLI: 0 ok, 1 the result cannot be rendered (failed job, malformed
or unknown result), 2 usage or I/O error.
"""

import argparse
import json
import os
import sys

from modeshaper_report import kinds, page
from modeshaper_report.errors import ReportError
from modeshaper_report.reader import Node, envelope

OK, BAD_RESULT, USAGE = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        sys.stderr.write(f"modeshaper-report: {message}\n")
        sys.exit(USAGE)


def _parser():
    p = _Parser(prog="modeshaper-report",
                description="Figures (PNG + SVG) and one self-contained HTML page from a modeshaper result.")
    p.add_argument("result", help="result JSON written by `modeshaper run JOB.json --out RESULT.json` ('-' = stdin)")
    p.add_argument("--out", required=True, metavar="DIR", help="directory for index.html, figures and manifest.json")
    p.add_argument("--job", metavar="JOB.json",
                   help="the job that produced the result; specify needs it to draw the desired trajectories, "
                        "simulate to draw its reference")
    return p


def _load(path, what):
    try:
        if path == "-":
            text = sys.stdin.read()
        else:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
    except OSError as e:
        raise OSError(f"cannot read {what} {path}: {e.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise ReportError(f"not valid JSON ({e.msg} at line {e.lineno}, column {e.colno})", "", path) from None


def build(result_doc, result_source, outdir, job_doc=None, job_source=""):
    """Renders one result into outdir; returns the HTML page's path. Raises ReportError."""
    kind, result, meta = envelope(result_doc, result_source)
    render = kinds.renderer(kind, result_source)
    spec = None
    if job_doc is not None:
        job = Node(job_doc, "", job_source)
        if not isinstance(job_doc, dict):
            job.fail("expected a job object with 'kind' and 'spec'")
        job_kind = job.string("kind")
        if job_kind != kind:
            job.at("kind").fail(f"= {job_kind!r}, but the result is of kind {kind!r}")
        spec = job.at("spec")
    os.makedirs(outdir, exist_ok=True)
    report = render(kinds.Context(result, spec, outdir, meta, result_source))
    return page.write(report, outdir, os.path.basename(result_source))


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        doc = _load(args.result, "result")
        job = _load(args.job, "job") if args.job else None
        path = build(doc, args.result, args.out, job, args.job or "")
    except ReportError as e:
        sys.stderr.write(f"modeshaper-report: {e}\n")
        return BAD_RESULT
    except OSError as e:
        sys.stderr.write(f"modeshaper-report: {e}\n")
        return USAGE
    print(path)
    return OK
