"""specify (ch. IV): desired trajectories, their Fourier representation, the simulated
response (Figs. 18-21), the forcing function (eq. 52 / 55) and the eigenvalues (eq. 54)."""

import numpy as np

from modeshaper_report import style, waveforms
from modeshaper_report.kinds import common
from modeshaper_report.page import Report, Section, Table


class Design:
    """The parts of a specify result the figures need, checked for consistent shapes."""

    def __init__(self, r):
        self.n = r.integer("states")
        self.h = r.integer("harmonics")
        self.period = r.number("period")
        if self.period <= 0:
            r.at("period").fail(f"= {self.period}: must be > 0")
        self.omega = r.number("omega", 2 * np.pi / self.period)
        self.zeta = r.number("damping_ratio", None)
        self.x = r.at("eigenvectors").complex_matrix(rows=self.n, cols=self.h)
        coeffs = r.at("fourier").at("coefficients")
        self.f = coeffs.complex_matrix(cols=self.h)
        self.dc = r.at("fourier").at("dc_removed").vector(self.f.shape[0])
        self.lam = r.at("eigenvalues").complex_vector(self.h)
        self.achieved = (r.at("achieved_eigenvalues").complex_vector()
                         if r.has("achieved_eigenvalues") else None)

    def fourier(self, i, t):
        """eq. 40: 2 Re(sum_n X_in e^{j n w t})."""
        n = np.arange(1, self.h + 1)
        return 2.0 * np.real(np.exp(1j * self.omega * np.outer(t, n)) @ self.x[i])


def _layout(ctx, d):
    """(labels, trajectories per state or None) from the job, or generic labels without it."""
    if ctx.spec is None:
        return common.state_labels(d.n), [None] * d.n
    trajs = waveforms.read_trajectories(ctx.spec)
    waveforms.check_job_matches(ctx.spec, ctx.result, ctx.source)
    if len(trajs) != d.f.shape[0]:
        ctx.spec.at("trajectories").fail(
            f"has {len(trajs)} trajectories, the result has Fourier coefficients for {d.f.shape[0]}:"
            " --job is not the job that produced this result")
    roles = waveforms.state_layout(ctx.spec, len(trajs))
    if len(roles) != d.n:
        ctx.spec.fail(f"describes {len(roles)} states, the result has {d.n}: "
                      "--job is not the job that produced this result")
    names, per_state = [], []
    for role, j in roles:
        if role == "specified":
            names.append(trajs[j].name)
            per_state.append((j, trajs[j]))
        else:
            names.append(trajs[j].name + "_dot" if role == "velocity" else f"derived {j + 1}")
            per_state.append(None)
    labels = common.state_labels(d.n, names=names)
    for label, (role, _) in zip(labels, roles):
        if role == "velocity":
            label.unit = "job units/s"
    return labels, per_state


def _desired_figures(ctx, d, labels, per_state):
    t = np.linspace(0.0, d.period, 1200)
    curves = [("desired", style.DESIRED, "-",
               lambda i, tt: per_state[i][1].evaluate(tt, d.period) if per_state[i] else None),
              ("Fourier representation (eq. 40, + DC)", style.FOURIER, "-",
               lambda i, tt: d.fourier(i, tt) + (d.dc[per_state[i][0]] if per_state[i] else 0.0))]
    figs = common.comparison_figures(
        ctx.outdir, "specify_desired", labels, (t[0], t[-1]), curves,
        "Desired trajectories and their Fourier representation (Figs. 18-19)",
        f"One period P = {d.period:.4g} s with H = {d.h} harmonics; the DC part the Fourier step "
        "removes is added back for comparison. Derived states show the Fourier representation only.")
    return figs


def _response_fn(block, samples, n):
    """The response over the last period: full rate when the engine wrote it, else decimated."""
    fp = common.final_period(block, n)
    return fp.response if fp is not None else common.interp_response(samples)


def _comparison_figures(ctx, d, labels, per_state, samples, block):
    window = common.final_window(block, samples, d.period)
    curves = [("desired (DC removed)", style.DESIRED, "-",
               lambda i, tt: (per_state[i][1].evaluate(tt, d.period) - d.dc[per_state[i][0]])
               if per_state[i] else None),
              # wide and translucent under the response, which matches it once settled
              ("Fourier representation", style.FOURIER, "-", d.fourier, {"linewidth": 4.0, "alpha": 0.45}),
              ("simulated response", style.RESPONSE, "-", _response_fn(block, samples, d.n))]
    return common.comparison_figures(
        ctx.outdir, "specify_comparison", labels, window, curves,
        "System response compared to the desired response (Fig. 21)",
        f"The last full period of the simulation, {window[0]:.4g}-{window[1]:.4g} s"
        + common.sampling_text(block) + "; " + common.settling_text(block) + ".")


def _forcing_figure(ctx, d, forcing):
    t = np.linspace(0.0, d.period, 800)
    u_exact = common.sinusoid_sum(forcing.at("exact").at("sinusoids"), t)
    u_approx = common.sinusoid_sum(forcing.at("approximate").at("sinusoids"), t)
    m = u_exact.shape[0]
    labels = [common.StateLabel(f"u{j + 1}", "input units") for j in range(m)]
    curves = [("exact, eq. 52", style.RESPONSE, "-", lambda j, tt: np.interp(tt, t, u_exact[j])),
              ("approximate, eq. 55", style.DESIRED, "--", lambda j, tt: np.interp(tt, t, u_approx[j]))]
    return common.comparison_figures(
        ctx.outdir, "specify_forcing", labels, (0.0, d.period), curves,
        "Forcing function per input over one period",
        "u_i(t) = Σ_n a_in sin(n ω t + φ_in); the exact forcing solves F = X G U in least squares.")


def _forcing_table(forcing):
    rows = []
    ex = forcing.at("exact").at("sinusoids").items()
    ap = forcing.at("approximate").at("sinusoids").items()
    for k, s in enumerate(ex):
        rows.append([s.integer("harmonic", k + 1), s.number("omega"), s.number("residual", None),
                     ap[k].number("residual", None) if k < len(ap) else None,
                     float(np.max(s.at("amplitude").vector()))])
    return Table("Forcing per harmonic", ["harmonic n", "ω [rad/s]", "residual eq. 52", "residual eq. 55",
                                          "max amplitude [input units]"], rows,
                 "residual = ||X G(jnω) U_n − F_n|| / ||F_n||")


def _eigen_figure(ctx, d):
    fig, axes = style.new_figure(rows=1, row_in=4.2)
    spec = np.concatenate([d.lam, np.conj(d.lam)])
    common.eigenvalue_plane(axes[0, 0], specified=spec, achieved=d.achieved)
    return style.save(fig, ctx.outdir, "specify_eigenvalues", "Specified and achieved eigenvalues (eq. 54)",
                      "λ_n = −ζ n ω ± j n ω and the eigenvalues of the desired Ã = X Λ X⁻¹.")


def _state_table(r, d, labels, per_state):
    fid = r.at("fidelity").at("fourier_vs_desired")
    corr = fid.at("correlation").vector(d.f.shape[0])
    rms = fid.at("relative_rms").vector(d.f.shape[0])
    f = r.get("forcing")
    ex = f.at("exact").at("fidelity").vector(d.n) if f else None
    ap = f.at("approximate").at("fidelity").vector(d.n) if f else None
    sim = r.get("simulation")
    fp = sim.get("final_period") if sim else None
    vs_ref = fp.at("correlation_vs_reference").vector(d.n) if fp and fp.has("correlation_vs_reference") else None
    rows = []
    for i in range(d.n):
        j = per_state[i][0] if per_state[i] else (i if d.f.shape[0] == d.n else None)
        rows.append([labels[i].name,
                     corr[j] if j is not None else None, rms[j] if j is not None else None,
                     ex[i] if ex is not None else None, ap[i] if ap is not None else None,
                     vs_ref[i] if vs_ref is not None else None])
    return Table("Fidelity per state (eq. 16 correlation)",
                 ["state", "Fourier vs desired ρ", "relative RMS", "steady state (eq. 52) ρ",
                  "steady state (eq. 55) ρ", "last period vs Fourier ρ"], rows)


def _spacetime_figure(ctx, d, per_state, samples, block):
    """For bodies longer than one figure of panels: desired, Fourier and response as colour."""
    if samples is not None:
        window = common.final_window(block, samples, d.period)
    else:
        window = (0.0, d.period)
    t = np.linspace(window[0], window[1], 400)
    desired = None
    if all(p is not None for p in per_state):
        desired = np.array([p[1].evaluate(t, d.period) - d.dc[p[0]] for p in per_state])
    fourier = np.array([d.fourier(i, t) for i in range(d.n)])
    response = None
    if samples is not None:
        fn = _response_fn(block, samples, d.n)
        response = np.array([fn(i, t) for i in range(d.n)])
    return common.spacetime_figure(
        ctx.outdir, "specify_spacetime", "Travelling wave along the states (Figs. 18, 19, 21)",
        f"Every state over {'the last simulated' if samples is not None else 'one'} period, "
        f"{window[0]:.4g}-{window[1]:.4g} s; DC removed.", t,
        [("desired (DC removed)", desired), ("Fourier representation", fourier),
         ("simulated response", response)], "job units")


def render(ctx):
    r = ctx.result
    d = Design(r)
    labels, per_state = _layout(ctx, d)
    checks = r.get("checks")
    summary = [("states N", d.n), ("harmonics H", d.h), ("period P [s]", d.period),
               ("fundamental ω [rad/s]", d.omega), ("damping ratio ζ", d.zeta),
               ("unspecified eigenstates", r.integer("unspecified_eigenstates", d.n - 2 * d.h))]
    if checks is not None:
        summary += [("cond(X̃)", checks.number("condition_number", None)),
                    ("max |Im Ã| (relative)", checks.number("imag_residual", None)),
                    ("eigenvalue relative error", checks.number("eigenvalue_relative_error", None))]
    rep = Report(f"specify — {d.n} states, {d.h} harmonics", ctx.meta, summary)
    if ctx.spec is None:
        rep.notes.append("Desired trajectories are not in the result: pass the job with --job JOB.json "
                         "to draw them next to the Fourier representation.")
    if r.has("note"):
        rep.notes.append(r.string("note"))
    if len(labels) > common.MAX_STATE_PANELS:
        rep.notes.append(f"{len(labels)} states: panels show {common.MAX_STATE_PANELS} evenly spaced states.")
    sec = rep.add(Section("Trajectories and Fourier representation",
                          "Blue: desired; green: the Fourier representation that becomes the eigenvectors X = F/2 (eq. 46)."))
    sec.figures += _desired_figures(ctx, d, labels, per_state)
    sec.tables.append(_state_table(r, d, labels, per_state))
    rep.add(Section("Eigenvalues", figures=[_eigen_figure(ctx, d)]))
    forcing = r.get("forcing")
    if forcing is not None:
        rep.add(Section("Forcing function", figures=_forcing_figure(ctx, d, forcing),
                        tables=[_forcing_table(forcing)]))
    sim = r.get("simulation")
    if sim is not None:
        samples = common.Samples(sim.at("samples"), states=d.n)
        markers = []
        st = sim.get("settling")
        if st is not None and st.has("shape_time"):
            markers.append((st.number("shape_time"), "shape settled"))
        if st is not None and st.boolean("reached", False) and st.has("time"):
            markers.append((st.number("time"), "amplitude settled"))
        sec = rep.add(Section("Simulated response",
                              f"{sim.string('forcing', '?')} forcing from {sim.string('initial_state', '?')}; "
                              + common.settling_text(sim) + "."))
        sec.figures += common.response_figures(ctx.outdir, "specify_response", samples, labels,
                                               "Sinusoidal forcing function response (Fig. 20)",
                                               "Every state from the start of forcing.", markers)
        sec.figures += _comparison_figures(ctx, d, labels, per_state, samples, sim)
    if d.n > style.MAX_PANELS:
        samples = common.Samples(sim.at("samples"), states=d.n) if sim is not None else None
        rep.sections[0].figures.append(_spacetime_figure(ctx, d, per_state, samples, sim))
    return rep
