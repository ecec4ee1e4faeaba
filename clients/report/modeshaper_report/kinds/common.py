"""Pieces shared by several kinds: state labels, sampled responses, and their figures."""

import math

import numpy as np
from matplotlib.ticker import MaxNLocator

from modeshaper_report import style
from modeshaper_report.errors import ReportError

TIME_LABEL = "time t [s]"
# Vertical event lines (settling times): each its own colour and dash so that the legend tells them apart.
MARKER_STYLES = [":", "--", "-."]
MARKER_COLORS = ["#444444", "#e08a00", "#7b3fa0"]
MAX_STATE_PANELS = 3 * style.MAX_PANELS  # beyond this, evenly spaced states are shown


class StateLabel:
    def __init__(self, name, unit):
        self.name = name
        self.unit = unit

    @property
    def axis(self):
        return f"{self.name} [{self.unit}]"


def state_labels(n, model=None, names=None, default_unit="job units"):
    """Names and units of n states: a plant model's state list (``ModelJson``'s "states") when
    given and of the right length, else the given names, else x1..xn."""
    if model is not None and model.has("states"):
        states = model.at("states").items()
        if len(states) == n:
            return [StateLabel(s.string("name", f"x{i + 1}"), s.string("unit", "") or "1")
                    for i, s in enumerate(states)]
    names = names or [f"x{i + 1}" for i in range(n)]
    return [StateLabel(nm, default_unit) for nm in names]


def shown_states(n):
    """Indices of the states that get their own panel (all, up to MAX_STATE_PANELS)."""
    if n <= MAX_STATE_PANELS:
        return list(range(n))
    return sorted({int(round(k)) for k in np.linspace(0, n - 1, MAX_STATE_PANELS)})


class Samples:
    """A sampled response block: ``{"stride", "times", "states": {N x K}, "inputs": {m x K}}``."""

    def __init__(self, node, states=None):
        self.node = node
        self.times = node.at("times").vector()
        k = len(self.times)
        if k < 2:
            node.at("times").fail(f"has {k} samples, a response needs at least 2")
        if np.any(np.diff(self.times) <= 0):
            node.at("times").fail("must be strictly increasing")
        self.states = node.at("states").matrix(rows=states, cols=k)
        self.inputs = node.at("inputs").matrix(cols=k) if node.has("inputs") else np.zeros((0, k))


class FinalPeriod:
    """The last period at the full simulation rate (``final_period.samples``): times, states and,
    when the job had one, the reference at the same times."""

    def __init__(self, node, states):
        self.times = node.at("times").vector()
        k = len(self.times)
        if k < 2:
            node.at("times").fail(f"has {k} samples, a period needs at least 2")
        self.states = node.at("states").matrix(rows=states, cols=k)
        self.reference = node.at("reference").matrix(rows=states, cols=k) if node.has("reference") else None

    def response(self, i, t):
        return np.interp(t, self.times, self.states[i])

    def reference_at(self, i, t):
        return np.interp(t, self.times, self.reference[i])


def final_period(block, states):
    """The block's full-rate last period, or None when the engine did not write one."""
    fp = block.get("final_period")
    if fp is None or not fp.has("samples"):
        return None
    return FinalPeriod(fp.at("samples"), states)


def final_window(block, samples, period):
    """(start, end) of the last full period: the engine's final_period window when given."""
    fp = block.get("final_period")
    if fp is not None and fp.has("window_start"):
        return fp.number("window_start"), fp.number("window_end")
    end = samples.times[-1]
    return max(samples.times[0], end - period), end


def sinusoid_sum(sinusoids, t):
    """u(t) per input for [{"omega", "amplitude": [m], "phase": [m]}]: u_i = sum a_i sin(w t + phi_i)."""
    items = sinusoids.items()
    if not items:
        return np.zeros((0, len(t)))
    m = len(items[0].at("amplitude").vector())
    u = np.zeros((m, len(t)))
    for s in items:
        w = s.number("omega")
        a = s.at("amplitude").vector(m)
        ph = s.at("phase").vector(m) if s.has("phase") else np.zeros(m)
        u += a[:, None] * np.sin(w * t[None, :] + ph[:, None])
    return u


def sampling_text(block):
    """" sampled every 0.05 s" for the engine's full-rate last period, else ""."""
    fp = block.get("final_period")
    if fp is None or not fp.has("samples"):
        return ""
    t = fp.at("samples").at("times").vector()
    return f", sampled every {float(np.median(np.diff(t))):.3g} s (straight lines between samples)" if len(t) > 1 else ""


def settling_text(block):
    st = block.get("settling")
    if st is None:
        return ""
    parts = []
    if st.boolean("reached", False) and st.has("time"):
        parts.append(f"amplitude settled to {st.number('tolerance', 0.02):.0%} at t = {st.number('time'):.4g} s")
    else:
        pred = st.number("predicted_time", None)
        parts.append("amplitude not settled within the simulation"
                     + (f" (predicted {pred:.4g} s)" if pred is not None else ""))
    if st.has("shape_time"):
        parts.append(f"shape settled (correlation ≥ {st.number('shape_threshold', 0.99)}) at t = "
                     f"{st.number('shape_time'):.4g} s")
    return "; ".join(parts)


def response_figures(outdir, prefix, samples, labels, title, caption, markers=None, inputs_unit="input units"):
    """Fig. 20 style: every state against time, one panel per state (chunked), plus inputs.

    ``markers`` are (time, label) vertical lines such as the settling time."""
    figs = []
    idx = shown_states(len(labels))
    groups = style.chunks(idx)
    for g, group in enumerate(groups):
        fig, axes = style.new_figure(rows=len(group), sharex=True)
        for ax, i in zip(axes[:, 0], group):
            ax.plot(samples.times, samples.states[i], color=style.RESPONSE, label="simulated response")
            for k, (t, lab) in enumerate(markers or []):
                ax.axvline(t, color=MARKER_COLORS[k % len(MARKER_COLORS)],
                           linestyle=MARKER_STYLES[k % len(MARKER_STYLES)], linewidth=1.4, label=lab)
            ax.set_ylabel(labels[i].axis)
        axes[-1, 0].set_xlabel(TIME_LABEL)
        style.legend_once(fig, axes)
        name = prefix if len(groups) == 1 else f"{prefix}_{g + 1}"
        part = "" if len(groups) == 1 else f" ({g + 1}/{len(groups)})"
        figs.append(style.save(fig, outdir, name, title + part, caption))
    if samples.inputs.shape[0] > 0:
        fig, axes = style.new_figure(rows=1)
        ax = axes[0, 0]
        for j in range(min(samples.inputs.shape[0], len(style.SERIES))):
            ax.plot(samples.times, samples.inputs[j], color=style.SERIES[j], label=f"u{j + 1}", linewidth=1.0)
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel(f"input u [{inputs_unit}]")
        style.legend_above(ax, ncol=min(10, samples.inputs.shape[0]))
        shown = "" if samples.inputs.shape[0] <= len(style.SERIES) else f" (first {len(style.SERIES)})"
        figs.append(style.save(fig, outdir, prefix + "_inputs", "Applied inputs" + shown,
                               "The forcing applied during the simulation."))
    return figs


def comparison_figures(outdir, prefix, labels, window, curves, title, caption):
    """Fig. 21 / 27 style: per state, curves over a window of time.

    ``curves`` is a list of (label, colour, linestyle, fn[, plot keywords]) where fn(i, t) returns
    state i's values at times t, or None when that curve does not exist for state i. Curves are
    drawn in order, so a wide translucent curve listed first stays visible under a later one that
    matches it."""
    t = np.linspace(window[0], window[1], 600)
    figs = []
    groups = style.chunks(shown_states(len(labels)))
    for g, group in enumerate(groups):
        fig, axes = style.new_figure(rows=len(group), sharex=True)
        for ax, i in zip(axes[:, 0], group):
            for lab, color, ls, fn, *kw in curves:
                y = fn(i, t)
                if y is not None:
                    ax.plot(t, y, color=color, linestyle=ls, label=lab, **(kw[0] if kw else {}))
            ax.set_ylabel(labels[i].axis)
        axes[-1, 0].set_xlabel(TIME_LABEL)
        axes[-1, 0].set_xlim(window[0], window[1])
        style.legend_once(fig, axes, order=[c[0] for c in curves])
        name = prefix if len(groups) == 1 else f"{prefix}_{g + 1}"
        part = "" if len(groups) == 1 else f" ({g + 1}/{len(groups)})"
        figs.append(style.save(fig, outdir, name, title + part, caption))
    return figs


def interp_response(samples):
    """State i of a sampled response at arbitrary times (linear interpolation)."""
    return lambda i, t: np.interp(t, samples.times, samples.states[i])


def periodic_reference(period, states):
    """State i of a reference sampled evenly over [0, P): periodic linear interpolation,
    as the engine's ReferenceAt."""
    k = states.shape[1]
    grid = period * np.arange(k + 1) / k
    wrapped = np.concatenate([states, states[:, :1]], axis=1)
    return lambda i, t: np.interp(np.mod(t, period), grid, wrapped[i])


def eigenvalue_plane(ax, specified=None, achieved=None, phi=None, extra=None,
                     labels=("specified", "achieved eig(Ã)")):
    """Fig. 30A: eigenvalues on the complex plane; specified red stars, achieved blue circles,
    the phi limit on the real part as a green vertical line."""
    if achieved is not None and len(achieved):
        ax.plot(achieved.real, achieved.imag, "o", markersize=8, markerfacecolor="none",
                markeredgecolor=style.ACHIEVED, markeredgewidth=1.6, label=labels[1])
    if specified is not None and len(specified):
        ax.plot(specified.real, specified.imag, "*", markersize=11, color=style.SPECIFIED,
                label=labels[0])
    for lab, vals, marker, color in extra or []:
        ax.plot(vals.real, vals.imag, marker, color=color, label=lab)
    if phi is not None:
        ax.axvline(phi, color=style.PHI, linewidth=2.0, label=f"φ = {phi:.4g} 1/s")
    ax.axvline(0.0, color="black", linewidth=0.7)
    ax.axhline(0.0, color="black", linewidth=0.7)
    ax.set_xlabel("Re λ [1/s]")
    ax.set_ylabel("Im λ [rad/s]")
    style.legend_above(ax)


def require(cond, node, message):
    if not cond:
        node.fail(message)


def finite_or_none(x):
    return x if x is not None and math.isfinite(x) else None


__all__ = ["ReportError"]


def spacetime_figure(outdir, name, title, caption, t, panels, unit):
    """States (rows) against time as colour, one panel per (label, N x T matrix); the view of a
    travelling wave along a long body. All panels share one colour scale."""
    panels = [(lab, m) for lab, m in panels if m is not None]
    vmax = max(float(np.abs(m).max()) for _, m in panels) or 1.0
    fig, axes = style.new_figure(rows=len(panels), sharex=True, row_in=2.8)
    n = panels[0][1].shape[0]
    for ax, (lab, m) in zip(axes[:, 0], panels):
        im = ax.imshow(m, aspect="auto", origin="lower", cmap="RdBu_r", vmin=-vmax, vmax=vmax,
                       extent=(t[0], t[-1], 0.5, n + 0.5), interpolation="nearest")
        ax.set_title(lab, loc="left")
        ax.set_ylabel("state index")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(False)
    axes[-1, 0].set_xlabel(TIME_LABEL)
    fig.colorbar(im, ax=axes[:, 0].tolist(), label=f"value [{unit}]", shrink=0.9)
    return style.save(fig, outdir, name, title, caption)


def relative_to_first(x, ref=0):
    """Eigenvector elements relative to element ``ref`` (Fig. 30B: the magnitude of an
    eigenvector is arbitrary, so element ref is matched exactly): amplitude ratio and phase."""
    x = np.asarray(x, dtype=complex)
    if abs(x[ref]) == 0:
        return np.full(len(x), np.nan), np.full(len(x), np.nan)
    r = x / x[ref]
    return np.abs(r), np.angle(r)


def amplitude_phase_axes(ax_amp, ax_phase, element_labels, series, ref=0, legend=True):
    """Fig. 30B / 34-35: amplitude ratio and relative phase per eigenvector element.

    ``series`` is a list of (label, colour, marker, complex vector); each is shown relative to
    its element ``ref``."""
    idx = np.arange(1, len(element_labels) + 1)
    width = 0.8 / max(1, len(series))
    for k, (lab, color, marker, vec) in enumerate(series):
        amp, ph = relative_to_first(vec, ref)
        off = (k - (len(series) - 1) / 2) * width
        ax_amp.bar(idx + off, amp, width=width * 0.95, color=color, label=lab, alpha=0.85)
        ax_phase.plot(idx + off, ph, marker, color=color, markersize=8, label=lab, linestyle="none")
    for ax in (ax_amp, ax_phase):
        ax.set_xticks(idx)
        ax.set_xticklabels(element_labels, rotation=0 if len(idx) <= 12 else 90)
        ax.set_xlabel("eigenvector element")
    name = element_labels[ref]
    ax_amp.set_ylabel(f"amplitude |x_i / x_{name}| [1]")
    ax_phase.set_ylabel(f"phase ∠(x_i / x_{name}) [rad]")
    ax_phase.set_ylim(-np.pi * 1.1, np.pi * 1.1)
    ax_phase.axhline(0.0, color="black", linewidth=0.7)
    if legend:
        style.legend_above(ax_phase)
