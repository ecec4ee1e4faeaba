"""Shared helpers for the report tests: find the CLI, run jobs, render, and check a report.

The CLI is $MODESHAPER_CLI, else the newest build*/clients/cli/modeshaper in the repository.
"""

import base64
import html.parser
import json
import os
import struct
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402

HERE = Path(__file__).resolve().parent
REPORT_DIR = HERE.parent
REPO = REPORT_DIR.parent.parent
TOOL = REPORT_DIR / "modeshaper-report"
JOBS = HERE / "jobs"
FIXTURES = HERE / "fixtures"
EXAMPLES = REPO / "schemas" / "examples"
PYTHON = "/usr/bin/python3"

sys.path.insert(0, str(REPORT_DIR))
from modeshaper_report import style  # noqa: E402


def cli_path():
    env = os.environ.get("MODESHAPER_CLI")
    if env:
        return Path(env) if Path(env).is_file() else None
    found = [p for p in REPO.glob("build*/clients/cli/modeshaper") if p.is_file() and os.access(p, os.X_OK)]
    return max(found, key=lambda p: p.stat().st_mtime) if found else None


def cli_kinds():
    """The job kinds the CLI in use knows (empty without a CLI)."""
    cli = cli_path()
    if cli is None:
        return set()
    proc = subprocess.run([str(cli), "kinds"], capture_output=True, text=True, timeout=60)
    return {line.split("\t")[0] for line in proc.stdout.splitlines() if line.strip()}


def skip_unless_cli_knows(tc, kind):
    """A CLI older than the job kind is a stale build, not a failure of the report."""
    if kind not in cli_kinds():
        tc.skipTest(f"the CLI {cli_path()} does not know kind {kind!r}: rebuild it to run this")


def run_job(job, out):
    """Runs JOB through the CLI into OUT; returns the parsed result (asserts success)."""
    cli = cli_path()
    proc = subprocess.run([str(cli), "run", str(job), "--out", str(out), "--compact"], capture_output=True, text=True,
                          timeout=600)
    if proc.returncode != 0:
        raise AssertionError(f"modeshaper run {job} failed ({proc.returncode}): {proc.stderr}\n"
                             + (Path(out).read_text()[:2000] if Path(out).exists() else ""))
    return json.loads(Path(out).read_text())


def render(result, outdir, job=None):
    args = [PYTHON, str(TOOL), str(result), "--out", str(outdir)]
    if job is not None:
        args += ["--job", str(job)]
    return subprocess.run(args, capture_output=True, text=True, timeout=600)


def png_size(path):
    """(width, height) from the PNG header, independent of any image library."""
    with open(path, "rb") as fh:
        head = fh.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise AssertionError(f"{path} is not a PNG")
    return struct.unpack(">II", head[16:24])


class _PageScan(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.figures = {}   # data-png -> embedded bytes
        self.links = set()
        self._current = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "figure":
            self._current = a.get("data-png")
        elif tag == "img" and self._current:
            src = a.get("src", "")
            prefix = "data:image/png;base64,"
            self.figures[self._current] = base64.b64decode(src[len(prefix):]) if src.startswith(prefix) else None
        elif tag == "a" and "href" in a:
            self.links.add(a["href"])

    def handle_endtag(self, tag):
        if tag == "figure":
            self._current = None


def check_report(tc, outdir, expect_figures=()):
    """Every figure exists as PNG and SVG of the standard width, is not blank, and is embedded
    (byte-identical) and linked in index.html. Returns the manifest."""
    outdir = Path(outdir)
    manifest = json.loads((outdir / "manifest.json").read_text())
    page = (outdir / "index.html").read_text(encoding="utf-8")
    scan = _PageScan()
    scan.feed(page)
    figures = manifest["figures"]
    tc.assertTrue(figures, "the report has no figures")
    names = [f["name"] for f in figures]
    for want in expect_figures:
        tc.assertIn(want, names)
    on_disk = sorted(p.name for p in outdir.glob("*.png"))
    tc.assertEqual(on_disk, sorted(f["png"] for f in figures), "PNG files and manifest disagree")
    for f in figures:
        png = outdir / f["png"]
        svg = outdir / f["svg"]
        tc.assertTrue(png.is_file(), png)
        tc.assertTrue(svg.is_file(), svg)
        w, h = png_size(png)
        tc.assertEqual(w, style.WIDTH_PX, f"{png.name} width")
        tc.assertEqual((w, h), (f["width_px"], f["height_px"]), f"{png.name} size vs manifest")
        tc.assertGreaterEqual(h, 300, f"{png.name} height")
        img = mpimg.imread(png)[:, :, :3]
        tc.assertGreater(float(img.var()), 1e-3, f"{png.name} is blank (pixel variance)")
        ink = float((img.min(axis=2) < 0.9).mean())
        tc.assertGreater(ink, 0.01, f"{png.name} has almost nothing drawn ({ink:.2%} of pixels)")
        root = ET.parse(svg).getroot()
        tc.assertTrue(root.tag.endswith("svg"), f"{svg.name} is not SVG")
        tc.assertAlmostEqual(float(root.get("width").rstrip("pt")), w * 0.72, delta=1.0)
        tc.assertIn(f["png"], scan.figures, f"index.html does not show {f['png']}")
        tc.assertEqual(scan.figures[f["png"]], png.read_bytes(), f"embedded {f['png']} differs from the file")
        tc.assertIn(f["svg"], scan.links, f"index.html does not link {f['svg']}")
    tc.assertEqual(len(scan.figures), len(figures), "index.html shows figures the manifest does not list")
    return manifest


def tempdir():
    return tempfile.TemporaryDirectory(prefix="modeshaper-report-test-")
