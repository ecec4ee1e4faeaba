"""modeshaper-report RESULT.json [RESULT.json ...] --out DIR [--job JOB.json ...]

One result: writes DIR/index.html (one self-contained page, PNGs embedded as data URIs), every
figure as DIR/NAME.png and DIR/NAME.svg, and DIR/manifest.json; prints the page's path.
Several results: each gets that in DIR/<result file stem>/, and DIR/index.html links them and
compares the optimize results among them (Fig. 31, Table III); prints every page's path.
Exit codes as the modeshaper CLI: 0 ok, 1 the result cannot be rendered (failed job, malformed
or unknown result), 2 usage or I/O error.
"""

import argparse
import json
import os
import sys

from modeshaper_report import kinds, page, study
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
    p.add_argument("results", nargs="+", metavar="RESULT.json",
                   help="result JSON written by `modeshaper run JOB.json --out RESULT.json` ('-' = stdin)")
    p.add_argument("--out", required=True, metavar="DIR", help="directory for index.html, figures and manifest.json")
    p.add_argument("--job", metavar="JOB.json", action="append",
                   help="the job that produced the result (once per result, in the same order); specify needs "
                        "it to draw the desired trajectories, factorize the desired eigenstates, realize the "
                        "target matrix")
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
    """Renders one result into outdir; returns (page path, kind, result Node, meta, job spec Node
    or None). Raises ReportError."""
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
    return page.write(report, outdir, os.path.basename(result_source)), kind, result, meta, spec


def _source(path):
    return "<stdin>" if path == "-" else path


def _stem(path, used):
    base = os.path.basename(path)
    for suffix in (".json", ".result"):
        base = base[: -len(suffix)] if base.endswith(suffix) else base
    stem, k = base or "result", 2
    while stem in used:
        stem, k = f"{base}_{k}", k + 1
    used.add(stem)
    return stem


def run(results, outdir, jobs):
    """Renders every result; returns the pages written (the study page last)."""
    if jobs and len(jobs) != len(results):
        raise UsageError(f"--job given {len(jobs)} times for {len(results)} results: give it once per result, in order")
    if len(results) > 1 and "-" in results:
        raise UsageError("'-' (stdin) works for a single result only")
    jobs = jobs or [None] * len(results)
    if len(results) == 1:
        job_doc = _load(jobs[0], "job") if jobs[0] else None
        return [build(_load(results[0], "result"), _source(results[0]), outdir, job_doc, jobs[0] or "")[0]]
    entries, used = [], set()
    for res, job in zip(results, jobs):
        stem = _stem(res, used)
        job_doc = _load(job, "job") if job else None
        page_path, kind, node, meta, spec = build(_load(res, "result"), res, os.path.join(outdir, stem), job_doc,
                                                  job or "")
        entries.append((stem, kind, node, meta, page_path, spec))
    report = study.build(entries, outdir)
    return [e[4] for e in entries] + [page.write(report, outdir, f"{len(entries)} results")]


class UsageError(Exception):
    pass


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        pages = run(args.results, args.out, args.job)
    except ReportError as e:
        sys.stderr.write(f"modeshaper-report: {e}\n")
        return BAD_RESULT
    except (OSError, UsageError) as e:
        sys.stderr.write(f"modeshaper-report: {e}\n")
        return USAGE
    except Exception as e:  # a bug of ours must still not greet the user with a traceback
        if os.environ.get("MODESHAPER_REPORT_DEBUG"):
            raise
        sys.stderr.write(f"modeshaper-report: internal error ({type(e).__name__}: {e}) while rendering "
                         f"{', '.join(args.results)}; rerun with MODESHAPER_REPORT_DEBUG=1 for the traceback "
                         "and report it\n")
        return BAD_RESULT
    for p in pages:
        print(p)
    return OK
