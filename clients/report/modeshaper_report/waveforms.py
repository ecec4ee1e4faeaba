"""Desired trajectories of a specify job, evaluated in time.

The result does not repeat the designer's trajectories, so the report rebuilds them from the
job's spec with the same definitions as the engine (engine/include/modeshaper/spec/fourier.h):
a waveform over one period P delayed by ``phase`` radians of the fundamental, or samples over
one period joined by periodic linear interpolation. tests/test_waveforms.py checks the Fourier
coefficients of these curves against the engine's.
"""

import math

import numpy as np

from modeshaper_report.errors import ReportError

TWO_PI = 2.0 * math.pi
WAVEFORMS = ("square", "pulse", "sine", "triangle")


class Trajectory:
    """One state's desired motion: ``waveform`` (with amplitude, duty, phase, offset) or samples."""

    def __init__(self, name, waveform=None, amplitude=1.0, duty=0.5, phase=0.0, offset=0.0,
                 samples=None, times=None):
        self.name = name
        self.waveform = waveform
        self.amplitude = amplitude
        self.duty = duty
        self.phase = phase
        self.offset = offset
        self.samples = None if samples is None else np.asarray(samples, dtype=float)
        self.times = None if times is None else np.asarray(times, dtype=float)

    def evaluate(self, t, period):
        """f(t) for an array of times (any range: the trajectory is periodic)."""
        t = np.asarray(t, dtype=float)
        if self.waveform is not None:
            return self.offset + self._undelayed(np.mod(t - self.phase / TWO_PI * period, period), period)
        ts, fs = self._period_samples(period)
        # Periodic piecewise-linear interpolation, anchored at the first sample time.
        s = np.mod(t - ts[0], period) + ts[0]
        return np.interp(s, np.append(ts, ts[0] + period), np.append(fs, fs[0]))

    def _undelayed(self, s, period):
        a, width = self.amplitude, self.duty * period
        if self.waveform == "square":
            return np.where(s < width, a, 0.0)
        if self.waveform == "pulse":
            return np.where(s < width, a * 0.5 * (1.0 - np.cos(TWO_PI * s / max(width, 1e-300))), 0.0)
        if self.waveform == "sine":
            return a * np.sin(TWO_PI * s / period)
        # triangle: rises over [0, width), falls over the rest
        rise = a * s / width if width > 0 else np.zeros_like(s)
        fall = a * (period - s) / (period - width) if width < period else np.zeros_like(s)
        return np.where(s < width, rise, fall)

    def _period_samples(self, period):
        fs = self.samples
        if self.times is None:
            return period * np.arange(len(fs)) / len(fs), fs
        ts = self.times
        if len(ts) >= 2 and abs((ts[-1] - ts[0]) - period) <= 1e-12 * period:
            return ts[:-1], fs[:-1]
        return ts, fs

    def sample_points(self, period):
        """The designer's own sample points (t, f) over one period, or None for a waveform."""
        if self.samples is None:
            return None
        return self._period_samples(period)


def read_trajectories(spec):
    """Trajectory list from a specify job's ``spec`` Node (errors name the job field)."""
    out = []
    for i, t in enumerate(spec.at("trajectories").items()):
        name = t.string("name", "") or f"state {i + 1}"
        if t.has("waveform"):
            w = t.string("waveform")
            if w not in WAVEFORMS:
                t.at("waveform").fail(f"unknown waveform {w!r} (known: {', '.join(WAVEFORMS)})")
            out.append(Trajectory(name, waveform=w, amplitude=t.number("amplitude", 1.0),
                                  duty=t.number("duty", 0.5), phase=t.number("phase", 0.0),
                                  offset=t.number("offset", 0.0)))
        elif t.has("samples"):
            samples = t.at("samples").vector()
            if len(samples) < 3:
                t.at("samples").fail(f"needs at least 3 samples, got {len(samples)}")
            times = t.at("times").vector(len(samples)) if t.has("times") else None
            if times is not None and np.any(np.diff(times) <= 0):
                t.at("times").fail("must be strictly increasing")
            out.append(Trajectory(name, samples=samples, times=times))
        else:
            t.fail("gives neither 'waveform' nor 'samples'")
    if not out:
        spec.at("trajectories").fail("is empty")
    return out


def state_layout(spec, n_traj):
    """The role of every state after kinematic completion, as in specify.h.

    Returns one (role, j) per state: ("specified", j) is driven by trajectory j,
    ("velocity", j) is the velocity of trajectory j's position (mechanical completion:
    [velocities; positions] when velocity_first, the default, else [positions; velocities]),
    ("derived", k) is the k-th derived state of a general completion (appended after).
    """
    c = spec.get("completion")
    kind, order = "none", "velocity_first"
    if c is not None:
        kind = c.value if isinstance(c.value, str) else c.string("type")
        if isinstance(c.value, dict):
            order = c.string("order", order)
    specified = [("specified", j) for j in range(n_traj)]
    if kind == "none":
        return specified
    if kind == "mechanical":
        vel = [("velocity", j) for j in range(n_traj)]
        return vel + specified if order == "velocity_first" else specified + vel
    if kind == "general":
        return specified + [("derived", k) for k in range(c.at("a22").integer("rows"))]
    (c if isinstance(c.value, str) else c.at("type")).fail(
        f"unknown completion {kind!r} (known: none, mechanical, general)")


def check_job_matches(spec, result, source):
    """The job must be the one that produced the result: same period and trajectory count."""
    p_job = spec.number("period")
    p_res = result.number("period")
    if not math.isclose(p_job, p_res, rel_tol=1e-9, abs_tol=0.0):
        raise ReportError(f"period {p_job} s differs from the result's {p_res} s: "
                          "--job is not the job that produced this result", "/spec/period", source)
