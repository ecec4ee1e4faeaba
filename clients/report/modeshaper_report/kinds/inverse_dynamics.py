"""inverse_dynamics (ch. II): ground reactions computed against measured (Figs. 11-12), internal
forces along the body (Fig. 13), the thoracic boundary force (Fig. 14), and eq. 16 correlations."""

import numpy as np

from modeshaper_report import style
from modeshaper_report.kinds import common
from modeshaper_report.page import Report, Section, Table

FORCE_LABEL = "force / body weight [1]"


class Mode:
    """One inverse-dynamics solution (dynamic or quasi-static) of the result."""

    def __init__(self, node, frames, joints):
        self.node = node
        self.name = node.string("mode", "?")
        self.correlation = [(c.string("name", "?"), c.integer("joint", 0), c.number("x", None), c.number("y", None))
                            for c in node.at("correlation").items()]
        self.reactions = None
        if node.has("ground_reactions"):
            self.reactions = []
            for g in node.at("ground_reactions").items():
                self.reactions.append({k: g.at(k).vector(frames) if g.has(k) else None
                                       for k in ("x", "y", "measured_x", "measured_y")}
                                      | {"name": g.string("name", "?"), "joint": g.integer("joint", 0)})
        self.axial = node.at("internal").at("axial").matrix(rows=frames) if node.has("internal") else None
        self.thoracic = None
        if node.has("thoracic_force"):
            tf = node.at("thoracic_force")
            self.thoracic = {k: tf.at(k).vector(frames) for k in tf.keys() if k in ("x", "y", "axial", "shear")}


def _rho(v):
    return "ρ n/a" if v is None else f"ρ = {v:.3f}"


def reaction_figure(ctx, mode, times, bw, axis, fig_no):
    comp = "y" if axis == "vertical" else "x"
    items = mode.reactions
    rho = {c[0]: (c[3] if comp == "y" else c[2]) for c in mode.correlation}
    fig, axes = style.new_figure(rows=len(items), sharex=True, row_in=1.7)
    for ax, g in zip(axes[:, 0], items):
        ax.plot(times, g[comp] / bw, color=style.RESPONSE, label="inverse dynamics")
        if g["measured_" + comp] is not None:
            ax.plot(times, g["measured_" + comp] / bw, color=style.DESIRED, linestyle="--", label="measured")
        ax.set_ylabel(f"{g['name']}\n(joint {g['joint']})")
        ax.text(0.005, 0.95, _rho(rho.get(g["name"])), transform=ax.transAxes, va="top", ha="left",
                fontsize=9, bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8})
    axes[-1, 0].set_xlabel(common.TIME_LABEL)
    fig.supylabel(FORCE_LABEL)
    style.legend_once(fig, axes)
    return style.save(fig, ctx.outdir, f"inverse_dynamics_{axis}_{mode.name}",
                      f"{axis.capitalize()} ground reactions, computed vs measured ({mode.name}; Fig. {fig_no})",
                      f"Normalised by the body weight {bw:.4g} N; ρ is the eq. 16 correlation per proleg.")


def liftoff_frames(mode):
    """The frame at which each proleg lifts off: the first frame of a swing (computed vertical
    reaction below 2 % of its peak) after stance, or frame 0 when the trial starts in swing.
    Posterior to anterior as in Fig. 13; empty when no proleg ever lifts."""
    frames = []
    for g in sorted(mode.reactions or [], key=lambda g: g["joint"]):
        y = np.abs(g["y"])
        if not len(y) or y.max() == 0:
            continue
        swing = y < 0.02 * y.max()
        starts = np.nonzero(swing[1:] & ~swing[:-1])[0] + 1
        if len(starts):
            frames.append((int(starts[0]), f"lift-off {g['name']}"))
        elif swing[0]:
            frames.append((0, f"{g['name']} in swing from the start"))
    return frames


def internal_figures(ctx, mode, times, bw):
    figs = []
    axial = mode.axial
    joints = np.arange(1, axial.shape[1] + 1)
    picks = liftoff_frames(mode)
    if len(picks) < 2:
        picks = [(int(f), None) for f in np.linspace(0, axial.shape[0] - 1, 5)]
    fig, axes = style.new_figure(rows=1, row_in=4.0)
    ax = axes[0, 0]
    for k, (f, name) in enumerate(picks):
        label = f"t = {times[f]:.2f} s" + (f" ({name})" if name else "")
        ax.plot(joints, axial[f] / bw, "o-", color=style.SERIES[k % len(style.SERIES)], label=label)
    ax.axhline(0.0, color="black", linewidth=0.7)
    ax.set_xlabel("joint along the body, posterior → anterior [1]")
    ax.set_ylabel("axial internal force / body weight [1]")
    ax.set_xticks(joints)
    style.legend_above(ax, ncol=3)
    figs.append(style.save(fig, ctx.outdir, f"inverse_dynamics_internal_{mode.name}",
                           f"Axial internal forces along the body ({mode.name}; Fig. 13)",
                           "Compression > 0, tension < 0, at the lift-off of each proleg (the first "
                           "frame for a proleg already in swing when the recording starts)."))
    fig, axes = style.new_figure(rows=1, row_in=3.6)
    ax = axes[0, 0]
    v = float(np.abs(axial).max() / bw) or 1.0
    im = ax.imshow((axial / bw).T, aspect="auto", origin="lower", cmap="RdBu_r", vmin=-v, vmax=v,
                   extent=(times[0], times[-1], 0.5, axial.shape[1] + 0.5), interpolation="nearest")
    ax.set_xlabel(common.TIME_LABEL)
    ax.set_ylabel("joint [1]")
    ax.grid(False)
    fig.colorbar(im, ax=ax, label="axial force / body weight [1] (compression > 0)")
    figs.append(style.save(fig, ctx.outdir, f"inverse_dynamics_internal_map_{mode.name}",
                           f"Axial internal force over time and along the body ({mode.name})",
                           "Compression > 0 (red), tension < 0 (blue)."))
    return figs


def thoracic_figure(ctx, mode, times, bw, joint):
    fig, axes = style.new_figure(rows=1, row_in=3.4)
    ax = axes[0, 0]
    th = mode.thoracic
    names = {"y": "normal (vertical)", "axial": "axial", "x": "horizontal", "shear": "shear"}
    for k, key in enumerate(("y", "axial")):
        if key in th:
            ax.plot(times, th[key] / bw, color=style.SERIES[k], label=names[key])
    ax.set_xlabel(common.TIME_LABEL)
    ax.set_ylabel(FORCE_LABEL)
    style.legend_above(ax)
    return style.save(fig, ctx.outdir, f"inverse_dynamics_thoracic_{mode.name}",
                      f"Thoracic normal and axial force contribution at joint {joint} ({mode.name}; Fig. 14)",
                      "The boundary condition eq. 13 takes from the ground-reaction data.")


def correlation_figure(ctx, modes):
    names = [c[0] for c in modes[0].correlation]
    fig, axes = style.new_figure(rows=1, cols=2, row_in=3.4)
    width = 0.8 / len(modes)
    idx = np.arange(len(names))
    for col, (comp, title) in enumerate(((3, "vertical (Fig. 11)"), (2, "horizontal (Fig. 12)"))):
        ax = axes[0, col]
        for k, m in enumerate(modes):
            vals = [np.nan if c[comp] is None else c[comp] for c in m.correlation]
            ax.bar(idx + (k - (len(modes) - 1) / 2) * width, vals, width=width * 0.95,
                   color=style.SERIES[k], label=m.name)
        ax.set_xticks(idx)
        ax.set_xticklabels(names)
        ax.set_ylim(min(0.0, ax.get_ylim()[0]), 1.05)
        ax.set_xlabel("proleg")
        ax.set_ylabel("correlation ρ, eq. 16 [1]")
        ax.set_title(title, loc="left")
        style.legend_above(ax)
    return style.save(fig, ctx.outdir, "inverse_dynamics_correlation",
                      "Computed against measured ground reactions: correlation per proleg",
                      "eq. 16 correlation of each computed reaction with the measured one.")


def render(ctx):
    r = ctx.result
    model = r.at("model")
    bw = model.number("body_weight")
    if bw <= 0:
        model.at("body_weight").fail(f"= {bw}: must be > 0")
    frames = r.integer("frames")
    links = model.integer("links", None)
    modes = [Mode(m, frames, links) for m in r.at("inverse_dynamics").items()]
    if not modes:
        r.at("inverse_dynamics").fail("is empty: no inverse-dynamics solution to show")
    times = r.at("times").vector(frames) if r.has("times") else None
    ik = r.get("inverse_kinematics")
    summary = [("links", links), ("prolegs", len(model.at("prolegs")) if model.has("prolegs") else None),
               ("body weight [N]", bw), ("frames", frames), ("sample rate [Hz]", r.number("sample_rate", None))]
    if ik is not None and ik.has("rms_residual"):
        summary.append(("IK marker RMS residual, max [m]", ik.at("rms_residual").number("max", None)))
    for m in modes:
        mc = m.node.get("mean_correlation")
        if mc is not None:
            summary.append((f"mean ρ {m.name} (vertical, horizontal)",
                            f"{mc.number('y', float('nan')):.3f}, {mc.number('x', float('nan')):.3f}"))
    rep = Report(f"inverse_dynamics — {links} links, {frames} frames", ctx.meta, summary)
    sec = rep.add(Section("Ground reactions", figures=[correlation_figure(ctx, modes)]))
    rows = []
    for m in modes:
        rows += [[m.name, name, joint, y, x] for name, joint, x, y in m.correlation]
    sec.tables.append(Table("Correlation of computed with measured ground reactions (eq. 16)",
                            ["mode", "proleg", "joint", "vertical ρ", "horizontal ρ"], rows))
    if times is None or all(m.reactions is None for m in modes):
        rep.notes.append("The result has no time series (the job's output.series is false): only the "
                         "correlations can be drawn. Rerun with \"output\": {\"series\": true} for Figs. 11-14.")
    else:
        for m in modes:
            if m.reactions:
                sec.figures.append(reaction_figure(ctx, m, times, bw, "vertical", 11))
                sec.figures.append(reaction_figure(ctx, m, times, bw, "horizontal", 12))
        internal = rep.add(Section("Internal forces"))
        for m in modes:
            if m.axial is not None:
                internal.figures += internal_figures(ctx, m, times, bw)
            if m.thoracic is not None:
                joint = m.axial.shape[1] if m.axial is not None else (links or 0) + 1
                internal.figures.append(thoracic_figure(ctx, m, times, bw, joint))
    if r.has("quasi_static_test"):
        q = r.at("quasi_static_test")
        cc = q.get("correlation_change_percent")
        rep.add(Section("Quasi-static against dynamic", tables=[Table(
            "Effect of the inertial terms", ["quantity", "value"],
            [["mean ρ change, horizontal [%]", cc.number("x", None) if cc else None],
             ["mean ρ change, vertical [%]", cc.number("y", None) if cc else None],
             ["largest reaction difference / body weight", q.number("max_reaction_difference_fraction", None)]])]))
    if r.has("synthetic"):
        s = r.at("synthetic")
        rows = [["max joint position error [m]", s.number("max_joint_error", None)],
                ["max link length error [m]", s.number("max_length_error", None)],
                ["max link angle error [rad]", s.number("max_angle_error", None)]]
        for d in (s.at("dynamics").items() if s.has("dynamics") else []):
            rows.append([f"{d.string('mode', '?')}: max reaction error / body weight",
                         d.number("max_reaction_error_fraction", None)])
        rep.add(Section("Against the synthetic truth", tables=[Table("Recovery of the known crawl", ["quantity", "value"], rows)]))
    return rep
