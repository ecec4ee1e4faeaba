"""The report model (sections of figures and tables) and its one-file HTML page.

The page is self-contained: every PNG is embedded as a base64 data URI, so ``index.html`` can be
mailed or archived alone. The same directory also holds each figure as NAME.png and NAME.svg;
the page links the SVG (relative path) for print-quality copies, and ``manifest.json`` lists
every figure with its pixel size for programs.
"""

import base64
import html
import json
import os


class Table:
    def __init__(self, caption, header, rows, note=""):
        self.caption = caption
        self.header = header
        self.rows = rows
        self.note = note

    def manifest(self):
        return {"caption": self.caption, "header": self.header, "rows": self.rows}


class Section:
    def __init__(self, title, text="", figures=None, tables=None):
        self.title = title
        self.text = text
        self.figures = figures or []
        self.tables = tables or []


class Report:
    def __init__(self, title, meta, summary=None):
        self.title = title
        self.meta = meta
        self.summary = summary or []   # (label, value) pairs shown under the title
        self.sections = []
        self.notes = []                # things the report could not show, and why

    def add(self, section):
        self.sections.append(section)
        return section

    def figures(self):
        return [f for s in self.sections for f in s.figures]


_CSS = """
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;margin:2em auto;max-width:1240px;
color:#222;line-height:1.4;padding:0 1em}
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.2em;border-bottom:1px solid #ccc;
padding-bottom:.2em;margin-top:2em}
.meta{color:#555;font-size:.9em}
table{border-collapse:collapse;margin:.8em 0;font-size:.92em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#f2f4f7}td:first-child,th:first-child{text-align:left}
figure{margin:1em 0}figure img{max-width:100%;height:auto;border:1px solid #e3e3e3}
figcaption{font-size:.9em;color:#444}.notes{background:#fff6e0;border-left:4px solid #e0a000;
padding:.5em 1em}
"""


def _fmt(v):
    if isinstance(v, float):
        if v != v:
            return "NaN"
        if v == 0 or 1e-3 <= abs(v) < 1e5:
            return f"{v:.4g}"
        return f"{v:.3e}"
    if v is None:
        return "—"
    return str(v)


def _table_html(t):
    out = [f"<table><caption>{html.escape(t.caption)}</caption><tr>"]
    out += [f"<th>{html.escape(str(h))}</th>" for h in t.header]
    out.append("</tr>")
    for row in t.rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(_fmt(v))}</td>" for v in row) + "</tr>")
    out.append("</table>")
    if t.note:
        out.append(f"<p class='meta'>{html.escape(t.note)}</p>")
    return "".join(out)


def _figure_html(f, outdir):
    with open(os.path.join(outdir, f.png), "rb") as fh:
        data = base64.b64encode(fh.read()).decode("ascii")
    cap = html.escape(f.title + (". " + f.caption if f.caption else ""))
    return (f"<figure id='{html.escape(f.name)}' data-png='{html.escape(f.png)}'>"
            f"<img alt='{html.escape(f.title)}' width='{f.width_px}' height='{f.height_px}' "
            f"src='data:image/png;base64,{data}'>"
            f"<figcaption>{cap} <a href='{html.escape(f.svg)}'>SVG</a> · "
            f"<a href='{html.escape(f.png)}'>PNG</a></figcaption></figure>")


def write(report, outdir, source):
    """Writes index.html and manifest.json into outdir; returns the page's path."""
    m = report.meta
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{html.escape(report.title)}</title><style>{_CSS}</style></head><body>",
             f"<h1>{html.escape(report.title)}</h1>",
             f"<p class='meta'>result {html.escape(source)} · engine {html.escape(str(m['engine_version']))}"
             f" · job {html.escape(str(m['job_hash']))} · wall time {html.escape(_fmt(m['wall_time_s']))} s"
             f" · seed {html.escape(_fmt(m['seed']))}</p>"]
    if report.summary:
        parts.append(_table_html(Table("Summary", ["quantity", "value"], report.summary)))
    if report.notes:
        parts.append("<div class='notes'><p>" + "</p><p>".join(html.escape(n) for n in report.notes)
                     + "</p></div>")
    for s in report.sections:
        parts.append(f"<h2>{html.escape(s.title)}</h2>")
        if s.text:
            parts.append(f"<p>{html.escape(s.text)}</p>")
        parts += [_table_html(t) for t in s.tables]
        parts += [_figure_html(f, outdir) for f in s.figures]
    parts.append("</body></html>\n")
    page = os.path.join(outdir, "index.html")
    with open(page, "w", encoding="utf-8") as fh:
        fh.write("\n".join(parts))
    manifest = {"title": report.title, "source": source, "meta": m, "page": "index.html",
                "figures": [f.manifest() for f in report.figures()],
                "tables": [t.manifest() for s in report.sections for t in s.tables],
                "notes": report.notes}
    with open(os.path.join(outdir, "manifest.json"), "w", encoding="utf-8") as fh:
        json.dump(manifest, fh, indent=2, default=_fmt)
    return page
