"""realize (ch. V, Table I): the physical parameters and gains that reproduce a target Ã; the
target and realised Ã side by side, their eigenvalues, and the design."""

import numpy as np
from matplotlib.patches import Rectangle

from modeshaper_report import style
from modeshaper_report.kinds import common
from modeshaper_report.page import Report, Section, Table


def matrix_figure(ctx, labels, target, realised, mismatched):
    panels = [("target Ã (job)", target), ("realised Ã(p)", realised)]
    if target is not None:
        panels.append(("realised − target", realised - target))
    panels = [(lab, m) for lab, m in panels if m is not None]
    fig, axes = style.new_figure(rows=1, cols=len(panels), row_in=4.4)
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
        for i, j in mismatched:
            ax.add_patch(Rectangle((j - 1.5, i - 1.5), 1, 1, fill=False, edgecolor="black", linewidth=2))
        fig.colorbar(im, ax=ax, shrink=0.8, label="entry Ã_ij [unit(x_i) / (unit(x_j) s)]")
    return style.save(fig, ctx.outdir, "realize_a_tilde", "Target and realised closed-loop matrix Ã",
                      "Black squares: fixed entries of the model that could not take the target's value.")


def eigen_figure(ctx, target, realised):
    fig, axes = style.new_figure(rows=1, row_in=4.2)
    common.eigenvalue_plane(axes[0, 0], specified=None if target is None else np.linalg.eigvals(target),
                            achieved=np.linalg.eigvals(realised))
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
    rep.add(Section("Design", tables=[Table("Physical parameters and gains", ["parameter", "value", "unit",
                                                                              "at bound"], rows)]))
    return rep
