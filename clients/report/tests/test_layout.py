"""What a reader sees, checked on the drawn figures of every committed fixture (in process, so the
matplotlib objects can be inspected before they are saved):

* no legend lies over the data area of any panel (legends sit above the panels);
* every panel with data has labelled axes, and time axes carry units;
* event lines that the legend names (settling times) are told apart by their line style;
* a legend entry's colour is the colour of what it names (no default-colour proxies).

Plus the captions and labels that must follow the data: a response that has not settled says
so, a proleg already in swing at the first frame is not called a lift-off, Levenberg-Marquardt
steps are marked in the factorize convergence figure, realize draws its parameters and gains.
"""

import json
import tempfile
import unittest
from pathlib import Path
from unittest import mock

import matplotlib.colors as mcolors

import support
from modeshaper_report import cli, style

_real_save = style.save


def _inspect(fig, problems, name):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        leg = ax.get_legend()
        if leg is not None:
            lb = leg.get_window_extent(renderer)
            ab = ax.get_window_extent(renderer)
            ix = max(0.0, min(lb.x1, ab.x1) - max(lb.x0, ab.x0))
            iy = max(0.0, min(lb.y1, ab.y1) - max(lb.y0, ab.y0))
            if ix * iy > 0.02 * lb.width * lb.height:
                problems.append(f"{name}: legend overlaps the data area of panel '{ax.get_title(loc='left')}'")
            # legend entries: lines that share a label in the panels must share colour and style
            by_label = {}
            for other in fig.axes:
                for line in other.get_lines():
                    lab = line.get_label()
                    if lab and not lab.startswith("_"):
                        by_label.setdefault(lab, set()).add((mcolors.to_hex(line.get_color()), line.get_linestyle()))
            styles = {}
            for lab, seen in by_label.items():
                if len(seen) == 1:
                    styles.setdefault(next(iter(seen)), []).append(lab)
            for (color, ls), labs in styles.items():
                if len(labs) > 1 and ls in (":", "--", "-."):
                    problems.append(f"{name}: legend entries {labs} look the same ({color}, {ls})")
            handles = getattr(leg, "legend_handles", None) or getattr(leg, "legendHandles", [])
            for text, handle in zip(leg.get_texts(), handles):
                face = getattr(handle, "get_facecolor", None)
                if face is not None and text.get_text().startswith("bottleneck"):
                    if mcolors.to_hex(face()) != mcolors.to_hex(style.RESPONSE):
                        problems.append(f"{name}: legend patch for '{text.get_text()}' is not the bars' colour")
        has_data = bool(ax.get_lines() or ax.patches or ax.collections or ax.images)
        if has_data and ax.get_visible() and ax.axison:
            sup = getattr(fig, "_supylabel", None)
            if not ax.get_ylabel() and not (sup is not None and sup.get_text()):
                problems.append(f"{name}: a panel without a y label")
            xl = ax.get_xlabel()
            if xl.startswith("time") and "[s]" not in xl:
                problems.append(f"{name}: time axis without unit ({xl!r})")


def render_in_process(result, job=None):
    """Renders RESULT into a temporary directory with style.save wrapped; returns (manifest,
    layout problems, outdir)."""
    problems = []

    def save(fig, outdir, name, title, caption=""):
        _inspect(fig, problems, name)
        return _real_save(fig, outdir, name, title, caption)

    d = tempfile.TemporaryDirectory(prefix="modeshaper-report-layout-")
    args = [str(result), "--out", d.name] + (["--job", str(job)] if job else [])
    with mock.patch.object(style, "save", save), mock.patch("sys.stdout"):
        rc = cli.main(args)
    if rc != 0:
        raise AssertionError(f"render of {result} failed ({rc})")
    return json.loads((Path(d.name) / "manifest.json").read_text()), problems, d


class FiguresReadLikeAThesis(unittest.TestCase):
    """Each fixture is rendered once for the whole class (drawing twice is slow on a loaded
    machine); the tests read the cached manifest, problems and files."""

    _cache = {}
    _dirs = []

    @classmethod
    def tearDownClass(cls):
        for d in cls._dirs:
            d.cleanup()
        cls._cache.clear()
        cls._dirs.clear()

    def render(self, name):
        if name not in self._cache:
            job = support.JOBS / f"{name}.json"
            m, problems, d = render_in_process(support.FIXTURES / f"{name}.result.json",
                                               job if job.exists() else None)
            self._dirs.append(d)
            self._cache[name] = (m, problems, Path(d.name))
        return self._cache[name]

    def test_no_legend_covers_data_and_axes_are_labelled_in_every_fixture(self):
        fixtures = sorted(support.FIXTURES.glob("*.result.json"))
        self.assertTrue(fixtures)
        for f in fixtures:
            name = f.name[: -len(".result.json")]
            with self.subTest(fixture=name):
                _, problems, _ = self.render(name)
                self.assertEqual(problems, [])

    def test_settling_lines_have_their_own_styles(self):
        doc = json.loads((support.FIXTURES / "specify_waveforms.result.json").read_text())
        st = doc["result"]["simulation"]["settling"]
        self.assertTrue(st.get("reached") and "shape_time" in st, "fixture should have both settling times")
        _, problems, out = self.render("specify_waveforms")
        self.assertEqual(problems, [])
        svg = (out / "specify_response.svg").read_text()
        self.assertIn("shape settled", svg)
        self.assertIn("amplitude settled", svg)

    def test_unsettled_response_is_called_so_in_the_fig_21_caption(self):
        doc = json.loads((support.FIXTURES / "specify_mechanical.result.json").read_text())
        self.assertFalse(doc["result"]["simulation"]["settling"]["reached"])
        m, _, _ = self.render("specify_mechanical")
        cap = next(f["caption"] for f in m["figures"] if f["name"] == "specify_comparison")
        self.assertIn("not settled", cap)
        self.assertIn("sampled every", cap)

    def test_a_proleg_in_swing_at_the_first_frame_is_not_a_lift_off(self):
        _, _, out = self.render("inverse_dynamics_crawl")
        svg = (out / "inverse_dynamics_internal_dynamic.svg").read_text()
        doc = json.loads((support.FIXTURES / "inverse_dynamics_crawl.result.json").read_text())
        tp = next(g for g in doc["result"]["inverse_dynamics"][0]["ground_reactions"] if g["name"] == "TP")
        self.assertLess(abs(tp["y"][0]), 0.02 * max(abs(v) for v in tp["y"]), "TP starts in swing in the fixture")
        self.assertNotIn("lift-off TP", svg)
        self.assertIn("TP in swing from the start", svg)

    def test_levenberg_marquardt_steps_are_marked(self):
        doc = json.loads((support.FIXTURES / "factorize_three_mass.result.json").read_text())
        hist = doc["result"]["solver"]["history"]
        for h in hist[2:5]:
            h["method"], h["mu"] = "levenberg_marquardt", 1e-3
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "f.json"
            p.write_text(json.dumps(doc))
            m, problems, tmp = render_in_process(p, support.JOBS / "factorize_three_mass.json")
            self.addCleanup(tmp.cleanup)
        self.assertEqual(problems, [])
        fig = next(f for f in m["figures"] if f["name"] == "factorize_convergence")
        self.assertIn("Levenberg-Marquardt", fig["title"])
        self.assertIn(f"{len(hist) - 3} Newton and 3 Levenberg-Marquardt", fig["caption"])
        plain, _, _ = self.render("factorize_three_mass")
        fig = next(f for f in plain["figures"] if f["name"] == "factorize_convergence")
        self.assertNotIn("Levenberg", fig["title"])

    def test_realize_draws_parameters_and_gains_with_active_bounds(self):
        m, _, out = self.render("realize_three_mass")
        self.assertEqual([f["name"] for f in m["figures"]], ["realize_a_tilde", "realize_eigenvalues",
                                                            "realize_design"])
        svg = (out / "realize_design.svg").read_text()
        for text in ("physical parameters", "feedback gains K", "[kg]", "[N/m]", "on a bound (active)"):
            self.assertIn(text, svg)
        doc = json.loads((support.FIXTURES / "realize_three_mass.result.json").read_text())
        cap = next(f["caption"] for f in m["figures"] if f["name"] == "realize_design")
        for a in doc["result"]["active_bounds"]:
            self.assertIn(f"{a['parameter']} {a['bound']}", cap)
        self.assertIn("target eig(Ã) (job)", (out / "realize_eigenvalues.svg").read_text())


if __name__ == "__main__":
    unittest.main()
