"""simulate (Figs. 20, 26-27): the sampled response of a design, against the job's desired
reference when the job is given."""

import numpy as np

from modeshaper_report import style
from modeshaper_report.kinds import common
from modeshaper_report.page import Report, Section, Table


def _reference(ctx, n):
    """(period, states) of the job's reference, or None."""
    if ctx.spec is None or not ctx.spec.has("reference"):
        return None
    ref = ctx.spec.at("reference")
    period = ref.number("period")
    if period <= 0:
        ref.at("period").fail(f"= {period}: must be > 0")
    states = ref.at("states").matrix(rows=n)
    if states.shape[1] < 2:
        ref.at("states").fail("needs at least 2 columns (samples over one period)")
    return period, states


def _period(ctx, r, ref):
    if ref is not None:
        return ref[0]
    if ctx.spec is not None and ctx.spec.has("period"):
        return ctx.spec.number("period")
    fp = r.get("final_period")
    if fp is not None and fp.has("window_start"):
        return fp.number("window_end") - fp.number("window_start")
    return None


def fidelity_table(r, labels):
    fp = r.get("final_period")
    if fp is None:
        return None
    n = len(labels)
    vs_ss = fp.at("correlation_vs_steady_state").vector(n) if fp.has("correlation_vs_steady_state") else None
    vs_ref = fp.at("correlation_vs_reference").vector(n) if fp.has("correlation_vs_reference") else None
    rows = [[labels[i].name, vs_ss[i] if vs_ss is not None else None, vs_ref[i] if vs_ref is not None else None]
            for i in range(n)]
    return Table(f"Last period ({fp.number('window_start'):.4g}-{fp.number('window_end'):.4g} s), eq. 16 correlation",
                 ["state", "vs steady state ρ", "vs reference ρ"], rows)


def render_response(ctx, r, prefix, title, labels, ref, period):
    """The response sections shared by simulate and the kinds that embed a simulation."""
    samples = common.Samples(r.at("samples"), states=len(labels))
    markers = []
    st = r.get("settling")
    if st is not None and st.boolean("reached", False) and st.has("time"):
        markers.append((st.number("time"), "amplitude settled"))
    if st is not None and st.has("shape_time"):
        markers.append((st.number("shape_time"), "shape settled"))
    sec = Section("Simulated response", (r.string("method", "") + "; " if r.has("method") else "")
                  + common.settling_text(r) + ".")
    sec.figures += common.response_figures(ctx.outdir, prefix + "_response", samples, labels,
                                           title + " (Figs. 20, 26)", "Every state from t = 0.", markers)
    fp = common.final_period(r, len(labels))
    curves = [("simulated response", style.RESPONSE, "-",
               fp.response if fp is not None else common.interp_response(samples))]
    if ref is not None:
        curves.insert(0, ("desired (job reference)", style.DESIRED, "-", common.periodic_reference(*ref)))
    elif fp is not None and fp.reference is not None:
        curves.insert(0, ("desired (reference)", style.DESIRED, "-", fp.reference_at))
    if period is not None and period > 0:
        window = common.final_window(r, samples, period)
        title = ("Response against the desired response (Fig. 27)" if len(curves) > 1
                 else "Last full period of the response (no reference in the job, or no --job)")
        sec.figures += common.comparison_figures(
            ctx.outdir, prefix + "_comparison", labels, window, curves, title,
            f"The last full period, {window[0]:.4g}-{window[1]:.4g} s" + common.sampling_text(r) + "; "
            + common.settling_text(r) + ".")
    t = fidelity_table(r, labels)
    if t is not None:
        sec.tables.append(t)
    return sec


def render(ctx):
    r = ctx.result
    samples_states = r.at("samples").at("states").integer("rows")
    n = r.integer("states", samples_states)
    labels = common.state_labels(n, r.get("model"))
    ref = _reference(ctx, n)
    period = _period(ctx, r, ref)
    summary = [("states", n), ("inputs", r.integer("inputs", None)),
               ("spectral abscissa [1/s]", r.number("spectral_abscissa", None)),
               ("steady-state amplitude", r.number("steady_state_amplitude", None)),
               ("period [s]", period)]
    rep = Report(f"simulate — {n} states", ctx.meta, summary)
    fp = r.get("final_period")
    ref_in_result = fp is not None and fp.has("samples") and fp.at("samples").has("reference")
    if ctx.spec is None and not ref_in_result:
        rep.notes.append("The result carries no reference: pass the job with --job JOB.json to draw its reference.")
    rep.add(render_response(ctx, r, "simulate", "Simulated response", labels, ref, period))
    if r.has("forcing") and len(r.at("forcing")):
        sins = r.at("forcing").items()
        rows = [[k + 1, s.number("omega")] + [f"{a:.4g} ∠ {p:.3f}" for a, p in
                                               zip(s.at("amplitude").vector(), s.at("phase").vector())]
                for k, s in enumerate(sins)]
        m = len(sins[0].at("amplitude").vector())
        rep.add(Section("Forcing", tables=[Table("Sinusoids u_i = a sin(ω t + φ), a ∠ φ [rad]",
                                                 ["term", "ω [rad/s]"] + [f"u{j + 1}" for j in range(m)], rows)]))
    if r.has("model"):
        model = r.at("model")
        if model.has("parameters"):
            units = model.get("units")
            rows = [[k, model.at("parameters").number(k), units.string(k, "") if units else ""]
                    for k in model.at("parameters").keys()]
            rep.add(Section("Design parameters", tables=[Table("Model parameters", ["parameter", "value", "unit"], rows)]))
    return rep
