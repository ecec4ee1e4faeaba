"""shapeability (app. F-G, eq. 112-113): the degree of shapeability δ, where it comes from row
by row, and the association of cross-row constraints."""

import numpy as np
from matplotlib.patches import Patch

from modeshaper_report import style
from modeshaper_report.page import Report, Section, Table


def actuator_label(spec):
    """"actuated 1, 3 of 3 masses" from the job's model, or None without a job."""
    if spec is None or not spec.has("model"):
        return None
    m = spec.at("model")
    size = next((m.integer(k) for k in ("masses", "links", "cavities") if m.has(k)), None)
    for key in ("actuated", "pumped"):
        if m.has(key):
            idx = [str(int(v)) for v in m.at(key).vector()]
            return f"{m.string('type', '?')}: {key} {', '.join(idx) or 'none'}" + (f" of {size}" if size else "")
    return m.string("type", None)


class Shape:
    def __init__(self, r):
        self.delta = r.integer("delta")
        self.as_written = r.integer("delta_as_written", None)
        self.rows = [{"row": x.integer("row"), "state": x.string("state", str(x.integer("row"))),
                      "treatment": x.string("treatment", "counted"),
                      "free": x.integer("free_parameters"), "associated": x.integer("associated_constraints"),
                      "after": x.integer("free_after_association"), "entries": x.integer("entries", None),
                      "within": x.integer("within_row_constraints", None)}
                     for x in r.at("rows").items()]
        self.bottleneck = {int(v) for v in r.at("bottleneck_rows").vector()} if r.has("bottleneck_rows") else set()
        self.verdict = r.string("verdict", None)
        self.eigenstates = r.integer("eigenstates", None)


def rows_figure(ctx, shape):
    rows = [x for x in shape.rows if x["treatment"] == "counted"]
    fig, axes = style.new_figure(rows=1, row_in=3.8)
    ax = axes[0, 0]
    idx = np.arange(len(rows))
    ax.bar(idx - 0.2, [x["free"] for x in rows], width=0.4, color=style.DESIRED, label="free parameters in the row")
    colors = [style.RESPONSE if x["row"] in shape.bottleneck else style.FOURIER for x in rows]
    ax.bar(idx + 0.2, [x["after"] for x in rows], width=0.4, color=colors,
           label="free after associating cross-row constraints")
    ax.axhline(shape.delta, color="black", linestyle="--", linewidth=1.2, label=f"δ = {shape.delta} (eq. 113: minimum)")
    ax.set_xticks(idx)
    ax.set_xticklabels([x["state"] for x in rows], rotation=0 if len(rows) <= 12 else 90)
    ax.set_ylim(0, max([x["free"] for x in rows] + [shape.delta, 1]) * 1.15)
    ax.set_xlabel("row of Ã (state)")
    ax.set_ylabel("free parameters [1]")
    handles, labels = ax.get_legend_handles_labels()
    # the "after" bars take one colour per row, so the legend gets one patch per meaning
    handles = [Patch(color=style.FOURIER) if lab.startswith("free after") else h for h, lab in zip(handles, labels)]
    if shape.bottleneck:
        handles.append(Patch(color=style.RESPONSE))
        labels.append("bottleneck row after association (sets δ)")
    style.legend_above(ax, ncol=2, handles=handles, labels=labels)
    return style.save(fig, ctx.outdir, "shapeability_rows", "Degree of shapeability row by row (eq. 112-113)",
                      "Red: bottleneck rows that set δ. Kinematic rows are satisfied by the eigenvector "
                      "and not counted.")


def render(ctx):
    r = ctx.result
    shape = Shape(r)
    st = r.get("structure")
    label = actuator_label(ctx.spec)
    summary = [("δ (eq. 113)", shape.delta), ("δ as written (thesis association)", shape.as_written),
               ("actuator set", label),
               ("states", st.integer("states", None) if st else None),
               ("non-fixed entries", st.integer("non_fixed_entries", None) if st else None),
               ("constraints", st.integer("constraints", None) if st else None),
               ("structure from", st.string("source", None) if st else None)]
    if shape.verdict is not None:
        summary.append((f"Q = {shape.eigenstates} eigenstates", shape.verdict))
    rep = Report(f"shapeability — δ = {shape.delta}", ctx.meta, summary)
    rows = [[x["row"], x["state"], x["treatment"], x["entries"], x["within"], x["free"], x["associated"], x["after"],
             "yes" if x["row"] in shape.bottleneck else ""] for x in shape.rows]
    sec = rep.add(Section("Rows", figures=[rows_figure(ctx, shape)], tables=[Table(
        "Free parameters per row", ["row", "state", "treatment", "non-fixed entries", "within-row constraints",
                                    "free parameters", "associated cross-row constraints", "free after", "bottleneck"],
        rows)]))
    if r.has("association"):
        arows = [[a.integer("constraint"), ", ".join(str(int(v)) for v in a.at("rows").vector()),
                  "yes" if a.boolean("cross_row", False) else "", a.get("row").value if a.has("row") else None,
                  "yes" if a.boolean("redundant", False) else "", a.string("path", "")]
                 for a in r.at("association").items()]
        sec.tables.append(Table("Association of constraints to rows (app. G)",
                                ["constraint", "rows", "cross-row", "associated to row", "redundant", "source"], arows))
    if r.has("range"):
        g = r.at("range")
        rep.add(Section("Shapeability over the bounds", g.string("note", ""), tables=[Table(
            "Range", ["quantity", "value"],
            [["δ at the design", g.integer("delta_at_design", None)], ["effective δ", g.integer("effective", None)],
             ["active bounds", ", ".join(f"{a.string('parameter')} ({a.string('bound')})"
                                         for a in g.at("active_bounds").items()) if g.has("active_bounds") else ""]])]))
    return rep
