"""pareto (app. F, Figs. 37-38): J1 (eigenstate error) against J2 (largest real part of the
unspecified eigenvalues), one front per actuator set, from the epsilon-constraint sweep."""

from modeshaper_report import style
from modeshaper_report.page import Report, Section, Table


def front_label(f):
    act = f.get("actuated")
    if act is not None and act.value is not None and isinstance(act.value, list):
        return f"inputs {', '.join(str(int(v)) for v in act.value) or 'none'}"
    return f"{f.integer('inputs')} input(s)"


def fronts_figure(ctx, fronts):
    fig, axes = style.new_figure(rows=1, row_in=4.2)
    ax = axes[0, 0]
    for k, f in enumerate(fronts):
        color = style.SERIES[k % len(style.SERIES)]
        pts = [p for p in f.at("points").items() if p.get("j1").value is not None and p.get("j2").value is not None]
        met = [p for p in pts if p.boolean("phi_met")]
        kept = sorted((p for p in met if not p.boolean("dominated")), key=lambda p: p.number("j2"))
        ax.plot([p.number("j2") for p in kept], [p.number("j1") for p in kept], "-o", color=color,
                label=front_label(f))
        dom = [p for p in met if p.boolean("dominated")]
        if dom:
            ax.plot([p.number("j2") for p in dom], [p.number("j1") for p in dom], "o", mfc="none", color=color)
        miss = [p for p in pts if not p.boolean("phi_met")]
        if miss:
            ax.plot([p.number("j2") for p in miss], [p.number("j1") for p in miss], "x", color=color)
    ax.plot([], [], "o", mfc="none", color="black", label="dominated point")
    ax.plot([], [], "x", color="black", label="bound on J2 not met")
    ax.set_xlabel("J2 = max Re λ over the unspecified eigenvalues [1/s]")
    ax.set_ylabel("J1 = ‖ÃX̃ − X̃Λ̃‖_F (eq. 29) [1]")
    style.legend_above(ax, ncol=5)
    return style.save(fig, ctx.outdir, "pareto_fronts", "J1-J2 fronts per actuator set (Figs. 37-38)",
                      "Each point is the best design found with J2 bounded by φ; lines join the non-dominated "
                      "points; open circles are dominated points, crosses missed φ. A larger actuator set "
                      "contains the smaller one's designs, so its front can only lie on or below it (the "
                      "result's nesting field records whether that held).")


def render(ctx):
    r = ctx.result
    fronts = list(r.at("fronts").items())
    summary = [("formulation", r.string("formulation", None)), ("backend", r.string("backend", None)),
               ("fronts", len(fronts))]
    rep = Report("pareto — J1 vs J2 fronts", ctx.meta, summary)
    rows = []
    for f in fronts:
        for p in f.at("points").items():
            rows.append([front_label(f), p.number("phi"), p.get("j1").value, p.get("j2").value,
                         "yes" if p.boolean("phi_met") else "no", "yes" if p.boolean("dominated") else "",
                         p.string("status", ""), p.string("source", ""), p.integer("starts", None)])
    rep.add(Section("Fronts", figures=[fronts_figure(ctx, fronts)], tables=[Table(
        "Front points", ["actuator set", "bound φ on J2", "J1", "J2", "φ met", "dominated", "status", "best from", "starts"], rows)]))
    return rep
