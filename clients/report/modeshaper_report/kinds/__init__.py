"""One renderer per job kind: ``render(ctx) -> page.Report``.

A renderer reads the result through ``ctx.result`` (a reader.Node) and, when the user passed
``--job``, the job's spec through ``ctx.spec``; it saves figures into ``ctx.outdir``.
"""

import importlib

from modeshaper_report.errors import ReportError

# kind -> module under modeshaper_report.kinds
RENDERERS = {
    "specify": "specify",
    "simulate": "simulate",
    "factorize": "factorize",
    "realize": "realize",
    "optimize": "optimize",
    "inverse_dynamics": "inverse_dynamics",
    "shapeability": "shapeability",
    "pareto": "pareto",
}


class Context:
    def __init__(self, result, spec, outdir, meta, source):
        self.result = result
        self.spec = spec
        self.outdir = outdir
        self.meta = meta
        self.source = source


def known_kinds():
    return sorted(RENDERERS)


def renderer(kind, source):
    if kind not in RENDERERS:
        raise ReportError(f"no report for job kind {kind!r} (known: {', '.join(known_kinds())})",
                          "/kind", source)
    return importlib.import_module(f"modeshaper_report.kinds.{RENDERERS[kind]}").render
