"""One look for every figure: sizes, colours, fonts, and how a figure is saved.

Colours follow the thesis' own figures: desired trajectories blue, Fourier representations
green, simulated/achieved responses red (Figs. 18-21, 27); specified eigenvalues red stars,
achieved ones blue circles, the phi limit a green vertical line (Fig. 30A).
"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend must be chosen first)

DPI = 100
WIDTH_IN = 12.0          # every figure is 1200 px wide
WIDTH_PX = int(WIDTH_IN * DPI)
ROW_IN = 2.2             # height of one row of panels
HEADER_IN = 0.9          # title, legend and x label
MAX_PANELS = 8           # per-state panels per figure; more states continue on the next figure

DESIRED = "#1f5fbf"
FOURIER = "#2a9d3a"
RESPONSE = "#c8302a"
STEADY = "#7a7a7a"
SPECIFIED = "#c8302a"
ACHIEVED = "#1f5fbf"
PHI = "#2a9d3a"
SERIES = ["#1f5fbf", "#c8302a", "#2a9d3a", "#e08a00", "#7b3fa0", "#168c8c", "#8c564b", "#d6469a",
          "#5a5a5a", "#9aa21e"]

RC = {
    "font.family": "DejaVu Sans",
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.fontsize": 9,
    "legend.framealpha": 0.85,
    "lines.linewidth": 1.5,
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "svg.fonttype": "none",
    "svg.hashsalt": "modeshaper",  # reproducible SVG ids
}


class Figure:
    """A saved figure: file names relative to the report directory and its pixel size."""

    def __init__(self, name, title, caption, width_px, height_px):
        self.name = name
        self.title = title
        self.caption = caption
        self.png = name + ".png"
        self.svg = name + ".svg"
        self.width_px = width_px
        self.height_px = height_px

    def manifest(self):
        return {"name": self.name, "title": self.title, "caption": self.caption, "png": self.png,
                "svg": self.svg, "width_px": self.width_px, "height_px": self.height_px}


def height_px(rows, row_in=ROW_IN):
    """Figure height in whole pixels for ``rows`` rows of panels of ``row_in`` inches."""
    return int(round((HEADER_IN + row_in * rows) * DPI))


def _inches(px):
    # A quarter pixel over, so that neither truncation nor rounding of px / DPI * DPI loses one.
    return (px + 0.25) / DPI


def new_figure(rows=1, cols=1, sharex=False, row_in=ROW_IN):
    """A figure of the standard width with rows x cols panels; axes always a 2-D array."""
    with plt.rc_context(RC):
        h = _inches(height_px(rows, row_in))
        fig, axes = plt.subplots(rows, cols, figsize=(_inches(WIDTH_PX), h), sharex=sharex, squeeze=False,
                                 layout="constrained")
    return fig, axes


def save(fig, outdir, name, title, caption=""):
    """Writes NAME.png and NAME.svg (same layout) and returns the Figure record."""
    with plt.rc_context(RC):
        fig.suptitle(title, fontsize=12, fontweight="bold")
        w, h = fig.get_size_inches()
        fig.savefig(os.path.join(outdir, name + ".png"), dpi=DPI, facecolor="white")
        fig.set_layout_engine("none")  # the SVG reuses the PNG's layout instead of solving it again
        fig.savefig(os.path.join(outdir, name + ".svg"), facecolor="white", metadata={"Date": None})
    plt.close(fig)
    return Figure(name, title, caption, int(w * DPI), int(h * DPI))


def legend_once(fig, axes, ncol=4, order=None):
    """One legend for a panel grid, above the top panel, with every label any panel uses (the
    constrained layout makes room for it)."""
    del fig
    seen = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    labels = [lab for lab in (order or []) if lab in seen] + [lab for lab in seen if lab not in (order or [])]
    if seen:
        axes.flat[0].legend([seen[lab] for lab in labels], labels, loc="lower right", bbox_to_anchor=(1.0, 1.0),
                            ncol=ncol, frameon=False, borderaxespad=0.2)


def legend_above(ax, ncol=4, handles=None, labels=None):
    """The legend of one panel above it, outside the data, so that it never covers a curve,
    a bar or a point (the constrained layout makes room for it)."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=min(ncol, len(handles)),
                  frameon=False, borderaxespad=0.2)


def chunks(seq, size=MAX_PANELS):
    """Splits per-state panels into figures of at most ``size`` panels."""
    return [seq[i:i + size] for i in range(0, len(seq), size)]
