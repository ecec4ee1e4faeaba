"""realize (ch. V, Table I): the physical parameters and gains that reproduce a target Ã; the
target and realised Ã side by side, their eigenvalues, and the design."""

import numpy as np
from matplotlib.patches import Patch, Rectangle

from modeshaper_report import style
from modeshaper_report.kinds import common
from modeshaper_report.page import Report, Section, Table


ANNOTATE_MAX = 8  # matrices up to this size get their entries written in the cells


def matrix_figure(ctx, labels, target, realised, mismatched):
    panels = [("target Ã (job)", target), ("realised Ã(p)", realised)]
    if target is not None:
        panels.append(("realised − target", realised - target))
    panels = [(lab, m) for lab, m in panels if m is not None]
    fig, axes = style.new_figure(rows=1, cols=len(panels), row_in=4.6)
    vmax = max(float(np.abs(m).max()) for _, m in panels[:2]) or 1.0
    n = realised.shape[0]
    names = [lab.name for lab in labels]
    for ax, (lab, m) in zip(axes[0], panels):
        diff = lab.startswith("realised −")
        v = (float(np.abs(m).max()) or 1.0) if diff else vmax
        im = ax.imshow(m, cmap="RdBu_r", vmin=-v, vmax=v, interpolation="nearest")
        ax.set_title(lab, loc="left")
        ax.set_xticks(range(n))
        ax.set_yticks(range(n))
        ax.set_xticklabels(names if n <= 12 else [], rotation=90)
        ax.set_yticklabels(names if n <= 12 else [])
        ax.set_xlabel("column (state)")
        ax.set_ylabel("row (state)")
        ax.grid(False)
        if n <= ANNOTATE_MAX:
            for (i, j), val in np.ndenumerate(m):
                text = "0" if val == 0 else (f"{val:.1e}" if diff else f"{val:.3g}")
                ax.text(j, i, text, ha="center", va="center", fontsize=7,
                        color="white" if abs(val) > 0.6 * v else "black")
        for i, j in mismatched:
            ax.add_patch(Rectangle((j - 1.5, i - 1.5), 1, 1, fill=False, edgecolor="black", linewidth=2))
        fig.colorbar(im, ax=ax, location="bottom", shrink=0.9, aspect=30, label="Ã_ij [unit(x_i) / (unit(x_j) s)]")
    return style.save(fig, ctx.outdir, "realize_a_tilde", "Target and realised closed-loop matrix Ã",
                      "Black squares: fixed entries of the model that could not take the target's value.")


def design_figure(ctx, params, units, active):
    """Table I as a figure: the physical parameters (positive, log scale) and the feedback gains,
    with the parameters that sit on a bound marked."""
    names = list(params.keys())
    values = {k: params.number(k) for k in names}
    gains = sorted((k for k in names if k.startswith("K") and k[1:].isdigit()), key=lambda k: int(k[1:]))
    physical = [k for k in names if k not in gains]
    panels = [(physical, "physical parameters"), (gains, "feedback gains K")]
    panels = [(keys, title) for keys, title in panels if keys]
    fig, axes = style.new_figure(rows=len(panels), row_in=2.8)
    for ax, (keys, title) in zip(axes[:, 0], panels):
        idx = np.arange(len(keys))
        vals = np.array([values[k] for k in keys])
        colors = [style.RESPONSE if k in active else style.ACHIEVED for k in keys]
        ax.bar(idx, vals, width=0.7, color=colors)
        if keys is physical and np.all(vals > 0):
            ax.set_yscale("log")
        ax.axhline(0.0, color="black", linewidth=0.7)
        unit = lambda k: (units.string(k, "") if units is not None else "") or "1"  # noqa: E731
        ax.set_xticks(idx)
        ax.set_xticklabels([f"{k}\n[{unit(k)}]" for k in keys], fontsize=8)
        ax.set_title(title, loc="left")
        ax.set_ylabel("value [unit under its name]")
    handles = [Patch(color=style.ACHIEVED), Patch(color=style.RESPONSE)]
    style.legend_above(axes[0, 0], handles=handles, labels=["within its bounds", "on a bound (active)"])
    return style.save(fig, ctx.outdir, "realize_design", "Realised parameters and gains (Table I)",
                      "Each parameter with its unit; red: the solver left it on a bound ("
                      + (", ".join(f"{k} {b}" for k, b in active.items()) or "none") + ").")


def eigen_figure(ctx, target, realised):
    fig, axes = style.new_figure(rows=1, row_in=4.2)
    common.eigenvalue_plane(axes[0, 0], specified=None if target is None else np.linalg.eigvals(target),
                            achieved=np.linalg.eigvals(realised),
                            labels=("target eig(Ã) (job)", "realised eig(Ã(p))"))
    return style.save(fig, ctx.outdir, "realize_eigenvalues", "Eigenvalues of the target and the realised Ã",
                      "Computed here with numpy.linalg.eigvals from the two matrices.")


def render(ctx):
    r = ctx.result
    design = r.at("design")
    realised = design.at("a_tilde").matrix()
    n = realised.shape[0]
    if realised.shape[1] != n:
        design.at("a_tilde").fail(f"is {n} x {realised.shape[1]}, expected a square matrix")
    labels = common.state_labels(n, design)
    target = ctx.spec.at("a_tilde").matrix(rows=n, cols=n) if ctx.spec is not None else None
    mismatched = [(e.at(0).integer(), e.at(1).integer()) for e in r.at("mismatched_fixed_entries").items()] \
        if r.has("mismatched_fixed_entries") else []
    summary = [("status", r.string("status")), ("objective", r.string("objective", "?")),
               ("objective value", r.number("objective_value", None)), ("gain effort", r.number("gain_effort", None)),
               ("residual ‖Ã(p) − target‖", r.number("residual", None)), ("tolerance", r.number("tolerance", None)),
               ("solver", f"{r.at('solver').string('backend', '?')} ({r.at('solver').get('status').value})"
                if r.has("solver") and r.at("solver").has("status") else None)]
    rep = Report(f"realize — {n} states, {r.string('status')}", ctx.meta, summary)
    if r.has("message") and r.string("message"):
        rep.notes.append(r.string("message"))
    if target is None:
        rep.notes.append("The target Ã is in the job, not the result: pass --job JOB.json to compare against it.")
    rep.add(Section("Closed-loop matrix", figures=[matrix_figure(ctx, labels, target, realised, mismatched),
                                                   eigen_figure(ctx, target, realised)]))
    params = design.at("parameters")
    units = design.get("units")
    active = {a.string("parameter"): a.string("bound") for a in r.at("active_bounds").items()} \
        if r.has("active_bounds") else {}
    rows = [[k, params.number(k), units.string(k, "") if units is not None else "", active.get(k, "")]
            for k in params.keys()]
    rep.add(Section("Design", figures=[design_figure(ctx, params, units, active)], tables=[Table("Physical parameters and gains", ["parameter", "value", "unit",
                                                                              "at bound"], rows)]))
    return rep
