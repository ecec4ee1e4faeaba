"""factorize (ch. V): the motion of the achieved eigenstates against the desired ones (Figs.
25-27), eigenvalues, eigenvector elements, and the Newton iteration (Fig. 23's bookkeeping)."""

import numpy as np

from modeshaper_report import style
from modeshaper_report.kinds import common
from modeshaper_report.page import Report, Section, Table


class Targets:
    """The job's target eigenvalues (N/2) and rank-ordered eigenvectors (N x H)."""

    def __init__(self, spec, n):
        self.eigenvalues = spec.at("eigenvalues").complex_vector()
        self.eigenvectors = spec.at("eigenvectors").complex_matrix(rows=n)
        if self.eigenvectors.shape[1] > len(self.eigenvalues):
            spec.at("eigenvectors").fail(f"has {self.eigenvectors.shape[1]} columns, more than the "
                                         f"{len(self.eigenvalues)} eigenvalues")


def modal_motion(x, lam, t):
    """eq. 40 form of the eigenstates' periodic part: 2 Re(sum_k x_k e^{j Im(lambda_k) t}),
    one row per state (the slow decay of a lightly damped mode is left out)."""
    return 2.0 * np.real(x @ np.exp(1j * np.outer(np.imag(lam), t)))


def motion_figures(ctx, labels, x, lam, targets, h):
    w = np.abs(np.imag(lam[:h]))
    w0 = float(w[w > 0].min()) if np.any(w > 0) else 1.0
    window = (0.0, 2 * 2 * np.pi / w0)
    t = np.linspace(*window, 800)
    achieved = modal_motion(x[:, :h], lam[:h], t)
    curves = []
    if targets is not None:
        desired = modal_motion(targets.eigenvectors[:, :h], targets.eigenvalues[:h], t)
        curves.append(("desired eigenstates", style.DESIRED, "-", lambda i, tt: np.interp(tt, t, desired[i])))
    curves.append(("achieved eigenstates", style.RESPONSE, "-", lambda i, tt: np.interp(tt, t, achieved[i])))
    return common.comparison_figures(
        ctx.outdir, "factorize_response", labels, window, curves,
        "Motion of the achieved eigenstates against the desired ones (Figs. 25-27)",
        f"2 Re Σ_k x_k e^(j ω_k t) over the {h} ranked target mode(s), two periods of the slowest; "
        "decay of the lightly damped modes left out.")


def convergence_figure(ctx, history):
    it = np.array([h.integer("iteration") for h in history], dtype=float)
    res = np.array([h.number("residual") for h in history])
    step = np.array([h.number("step") for h in history])
    method = [h.string("method", "newton") for h in history]
    lm = np.array([m != "newton" for m in method])
    fig, axes = style.new_figure(rows=1, row_in=3.6)
    ax = axes[0, 0]
    ax.semilogy(it, np.maximum(res, 1e-300), "o-", color=style.RESPONSE, label="max |h| before the step")
    ax.semilogy(it, np.maximum(step, 1e-300), "s--", color=style.DESIRED, label="max |α Δy|")
    if lm.any():
        ax.semilogy(it[lm], np.maximum(res[lm], 1e-300), "D", markersize=9, markerfacecolor="none",
                    markeredgecolor=style.SERIES[3], markeredgewidth=1.6, label="Levenberg-Marquardt step")
    ax.set_xlabel("iteration [1]")
    ax.set_ylabel("residual, step [1]")
    style.legend_above(ax)
    n_lm = int(lm.sum())
    title = ("Newton iteration on h(y) = 0 (eq. 68)" if not n_lm
             else "Newton / Levenberg-Marquardt iteration on h(y) = 0 (eq. 68)")
    return style.save(fig, ctx.outdir, "factorize_convergence", title,
                      f"Residual of the dual-domain equations and the step taken per iteration; "
                      f"{len(method) - n_lm} Newton and {n_lm} Levenberg-Marquardt step(s).")


def eigenvalue_figure(ctx, targets, computed):
    fig, axes = style.new_figure(rows=1, row_in=4.2)
    spec = None if targets is None else np.concatenate([targets.eigenvalues, np.conj(targets.eigenvalues)])
    common.eigenvalue_plane(axes[0, 0], specified=spec, achieved=computed)
    return style.save(fig, ctx.outdir, "factorize_eigenvalues", "Specified and computed eigenvalues",
                      "eig(Ã) of the returned Ã (Eigen::EigenSolver) against the job's eigenvalues.")


def eigenvector_figure(ctx, labels, x, targets, h):
    fig, axes = style.new_figure(rows=h, cols=2, row_in=3.0)
    for k, row in enumerate(axes):
        series = [("achieved", style.ACHIEVED, "o", x[:, k])]
        if targets is not None:
            series.insert(0, ("desired", style.SPECIFIED, "*", targets.eigenvectors[:, k]))
        common.amplitude_phase_axes(row[0], row[1], [lab.name for lab in labels], series, legend=k == 0)
        row[0].set_title(f"eigenvector {k + 1}: amplitude", loc="left")
        row[1].set_title(f"eigenvector {k + 1}: phase", loc="left")
    return style.save(fig, ctx.outdir, "factorize_eigenvectors", "Eigenvector elements, desired and achieved",
                      f"Relative to element {labels[0].name}.")


def element_table(r):
    rows = []
    for group in ("assigned", "augmented", "implied"):
        if not r.has(group):
            continue
        for e in r.at(group).items():
            rows.append([group, e.integer("eigenvector"), e.string("state_name", str(e.integer("state"))),
                         e.string("part"), e.number("value")])
    return Table("Eigenvector elements (Fig. 23 fill order)", ["role", "eigenvector", "state", "part", "value"], rows,
                 "assigned: specified by the designer and solved for; augmented: added after the rank check; "
                 "implied: fixed by the equations and earlier elements, so not specified.")


def _state_names(r, n):
    """State names from the element lists (each names its state), when they cover every state."""
    names = {}
    for group in ("assigned", "augmented", "implied"):
        for e in (r.at(group).items() if r.has(group) else []):
            if e.has("state_name"):
                names[e.integer("state") - 1] = e.string("state_name")
    return [names[i] for i in range(n)] if all(i in names for i in range(n)) else None


def render(ctx):
    r = ctx.result
    n = r.integer("states")
    a = r.at("a_tilde").matrix(rows=n, cols=n)
    x = r.at("eigenvectors").complex_matrix(rows=n)
    ver = r.at("verification")
    computed = ver.at("eigenvalues").complex_vector()
    labels = common.state_labels(n, names=_state_names(r, n))
    targets = Targets(ctx.spec, n) if ctx.spec is not None else None
    h = targets.eigenvectors.shape[1] if targets is not None else x.shape[1]
    lam = targets.eigenvalues if targets is not None else computed[: x.shape[1]]
    counts = r.at("counts")
    solver = r.at("solver")
    summary = [("status", r.string("status")), ("states N", n),
               ("unknowns (2N² + 2N)", counts.integer("unknowns_total", None)),
               ("free entries of Ã", counts.integer("free_entries", None)),
               ("equalities", counts.integer("equalities", None)),
               ("assigned eigenvector elements", counts.integer("assigned_elements", None)),
               ("Jacobian rank / columns", f"{r.at('rank').integer('rank')} / {r.at('rank').integer('columns')}"
                if r.has("rank") else None),
               ("linear solver (given → used)", f"{solver.string('linear_solver_given', '?')} → "
                                                f"{solver.string('linear_solver_used', '?')}"),
               ("Newton iterations", solver.integer("iterations", None)),
               ("final residual", solver.number("residual", None)),
               ("eigenvalue error", ver.number("eigenvalue_error", None)),
               ("assigned element error", ver.number("assigned_element_error", None))]
    rep = Report(f"factorize — {n} states, {r.string('status')}", ctx.meta, summary)
    if r.has("message") and r.string("message"):
        rep.notes.append(r.string("message"))
    if r.has("note"):
        rep.notes.append(r.string("note"))
    if targets is None:
        rep.notes.append("The desired eigenstates are in the job, not the result: pass --job JOB.json to draw them.")
    sec = rep.add(Section("Eigenstate motion"))
    sec.figures += motion_figures(ctx, labels, x, lam, targets, h)
    sec.figures.append(eigenvector_figure(ctx, labels, x, targets, h))
    if ver.has("target_match"):
        tm = ver.at("target_match").vector()
        sec.tables.append(Table("Match of each achieved eigenvector with its target",
                                ["eigenvector", "|⟨x, target⟩| / (|x| |target|)"],
                                [[k + 1, v] for k, v in enumerate(tm)]))
    rep.add(Section("Eigenvalues", figures=[eigenvalue_figure(ctx, targets, computed)]))
    sec = rep.add(Section("Solution", tables=[element_table(r)]))
    history = solver.get("history")
    if history is not None and len(history):
        sec.figures.append(convergence_figure(ctx, history.items()))
    if n <= 12:
        sec.tables.append(Table("Ã", [""] + [lab.name for lab in labels],
                                [[labels[i].name] + list(a[i]) for i in range(n)]))
    return rep
