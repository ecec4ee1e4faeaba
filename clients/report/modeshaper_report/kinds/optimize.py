"""optimize (ch. VI): eigenvalues against the phi limit (Fig. 30A, 32-33), amplitude and phase
per eigenvector element (Figs. 30B, 34-35), J_comp over the Monte Carlo trials (Fig. 31) and
the outcome table (Table III)."""

import numpy as np

from modeshaper_report import style
from modeshaper_report.kinds import common
from modeshaper_report.page import Report, Section, Table

# Table III's three outcomes, from a trial's status and phi flag.
MET, NOT_MET, FAILED = "φ constraint met", "φ constraint NOT met", "timed out OR diverged"
CONVERGED = ("converged", "phi_not_met")


def outcome(status, phi_met):
    if status in CONVERGED:
        return MET if phi_met and status == "converged" else NOT_MET
    return FAILED


class Configuration:
    """One optimize result: its label (formulation, backend, bounds) and its trials."""

    def __init__(self, r, label=None):
        self.r = r
        self.formulation = r.string("formulation", "?")
        self.backend = r.string("backend", "?")
        self.norm = r.string("norm", "?")
        self.phi = r.number("phi", None)
        self.label = label or f"{self.formulation} / {self.backend}"
        s = r.at("summary")
        self.trials_count = s.integer("trials")
        jc = s.at("j_comp")
        self.quantiles = {k: jc.number(k, None) for k in ("min", "q1", "median", "q3", "max")}
        self.status_counts = {k: s.at("status_counts").integer(k) for k in s.at("status_counts").keys()}
        self.trials = []
        if r.has("trials"):
            for t in r.at("trials").items():
                self.trials.append((t.string("status"), t.number("j_comp", None),
                                    t.boolean("phi_met", False)))

    def j_values(self):
        return np.array([j for _, j, _ in self.trials if j is not None], dtype=float)

    def outcomes(self):
        """Percentages of trials per Table III outcome (from the trials, else the status counts)."""
        counts = {MET: 0, NOT_MET: 0, FAILED: 0}
        if self.trials:
            for status, _, phi_met in self.trials:
                counts[outcome(status, phi_met)] += 1
            total = len(self.trials)
        else:
            for status, c in self.status_counts.items():
                counts[MET if status == "converged" else outcome(status, False)] += c
            total = sum(self.status_counts.values())
        return {k: (100.0 * v / total if total else float("nan")) for k, v in counts.items()}


def _box_stats(c):
    q = c.quantiles
    if any(q[k] is None for k in ("q1", "median", "q3")):
        return None
    return {"label": c.label, "med": q["median"], "q1": q["q1"], "q3": q["q3"],
            "whislo": q["min"] if q["min"] is not None else q["q1"],
            "whishi": q["max"] if q["max"] is not None else q["q3"], "fliers": []}


def jcomp_figure(outdir, name, configs):
    """Fig. 31: one box per configuration (median red, quartiles blue, every trial a red cross)."""
    stats = [(i, s) for i, s in ((i, _box_stats(c)) for i, c in enumerate(configs)) if s is not None]
    fig, axes = style.new_figure(rows=1, row_in=4.6)
    ax = axes[0, 0]
    if stats:
        ax.bxp([s for _, s in stats], positions=[i + 1 for i, _ in stats], showfliers=False, widths=0.5,
               boxprops={"color": style.ACHIEVED, "linewidth": 1.5},
               medianprops={"color": style.RESPONSE, "linewidth": 2.0},
               whiskerprops={"color": style.ACHIEVED, "linestyle": "--"},
               capprops={"color": style.ACHIEVED})
    positive = []
    for i, c in enumerate(configs):
        j = c.j_values()
        if len(j):
            jitter = np.linspace(-0.12, 0.12, len(j)) if len(j) > 1 else np.zeros(1)
            ax.plot(i + 1 + jitter, j, "x", color=style.RESPONSE, markersize=5, alpha=0.7,
                    label="trial" if i == 0 else None)
            positive += list(j[j > 0])
    positive += [v for c in configs for v in c.quantiles.values() if v is not None and v > 0]
    if positive and max(positive) / max(min(positive), 1e-300) > 100:
        ax.set_yscale("log")
    ax.set_xticks(range(1, len(configs) + 1))
    ax.set_xticklabels([c.label for c in configs], rotation=0 if len(configs) <= 4 else 30, ha="center" if len(configs) <= 4 else "right")
    ax.set_xlim(0.4, len(configs) + 0.6)
    ax.set_xlabel("configuration (formulation / backend)")
    ax.set_ylabel("J_comp (eq. 29) [1]")
    style.legend_above(ax)
    return style.save(fig, outdir, name, "J_comp over the Monte Carlo trials (Fig. 31)",
                      "Box: quartiles; red line: median; whiskers: min and max; crosses: every trial.")


def outcome_table(configs):
    """Table III: percentages of trials per outcome, one column per configuration."""
    per = [c.outcomes() for c in configs]
    rows = [[k] + [p[k] for p in per] for k in (MET, NOT_MET, FAILED)]
    rows.append(["trials"] + [c.trials_count for c in configs])
    return Table("Maximum unspecified eigenvalue limit, % of trials (Table III)",
                 ["outcome"] + [c.label for c in configs], rows,
                 "met: converged with every unspecified eigenvalue's real part ≤ φ; NOT met: converged "
                 "above φ; timed out or diverged: iteration limit, time limit, singular, diverged or infeasible.")


class Match:
    """The best trial's eigen-match diagnostics."""

    def __init__(self, diag, states):
        self.reference = diag.integer("reference_state", 1) - 1
        self.phi = diag.number("phi", None)
        self.unspecified = diag.at("unspecified_eigenvalues").complex_vector()
        self.targets = []
        for t in diag.at("targets").items():
            got = t.at("achieved_eigenvector").complex_vector(states)
            elements = t.at("elements").items()
            if len(elements) != states:
                t.at("elements").fail(f"has {len(elements)} entries, the model has {states} states")
            if t.has("target_eigenvector"):
                want = t.at("target_eigenvector").complex_vector(states)
            else:
                want = self._target_from_errors(got, elements)
            self.targets.append({
                "target": t.at("target_eigenvalue").complex(),
                "achieved": t.at("achieved_eigenvalue").complex(),
                "error": t.number("eigenvalue_error", None),
                "got": got, "want": want,
                "names": [e.string("state", f"x{i + 1}") for i, e in enumerate(elements)],
                "phase_error": [e.number("phase_error", None) for e in elements],
                "amplitude_error": [e.number("relative_amplitude_error", None) for e in elements]})

    def _target_from_errors(self, got, elements):
        """The engine scales the achieved eigenvector so element ref equals the target's and
        reports got/want = (1 + amplitude error) e^{j phase error} per element; invert that."""
        want = np.empty(len(got), dtype=complex)
        for i, e in enumerate(elements):
            ea = e.number("relative_amplitude_error", None)
            ep = e.number("phase_error", None)
            if ea is None or ep is None or 1.0 + ea <= 0:
                want[i] = np.nan
            else:
                want[i] = got[i] / ((1.0 + ea) * np.exp(1j * ep))
        return want


def eigenvalue_figure(outdir, match):
    fig, axes = style.new_figure(rows=1, row_in=4.6)
    spec = np.array([t["target"] for t in match.targets])
    got = np.array([t["achieved"] for t in match.targets])
    common.eigenvalue_plane(axes[0, 0], specified=np.concatenate([spec, np.conj(spec)]),
                            achieved=np.concatenate([got, np.conj(got)]), phi=match.phi,
                            extra=[("unspecified eig(Ã)", match.unspecified, "x", style.STEADY)])
    return style.save(fig, outdir, "optimize_eigenvalues",
                      "Specified and achieved eigenvalues with the φ limit (Fig. 30A)",
                      "Every unspecified eigenvalue must lie left of the φ line.")


def eigenvector_figure(outdir, match):
    fig, axes = style.new_figure(rows=len(match.targets), cols=2, row_in=3.2)
    for k, (row, t) in enumerate(zip(axes, match.targets)):
        common.amplitude_phase_axes(row[0], row[1], t["names"],
                                    [("specified", style.SPECIFIED, "*", t["want"]),
                                     ("achieved", style.ACHIEVED, "o", t["got"])], ref=match.reference,
                                    legend=k == 0)
        lam = t["target"]
        row[0].set_title(f"λ = {lam.real:.4g} {'+' if lam.imag >= 0 else '−'} {abs(lam.imag):.4g}j: amplitude",
                         loc="left")
        row[1].set_title("phase", loc="left")
    ref = match.targets[0]["names"][match.reference] if match.targets else "x1"
    return style.save(fig, outdir, "optimize_eigenvectors",
                      "Amplitude and phase per eigenvector element (Figs. 30B, 34-35)",
                      f"Relative to the reference element {ref}, which is matched exactly.")


def match_table(match):
    rows = []
    for t in match.targets:
        for name, ep, ea in zip(t["names"], t["phase_error"], t["amplitude_error"]):
            rows.append([f"{t['target'].real:.4g}{t['target'].imag:+.4g}j", name, ep, ea])
    return Table("Eigenvector match of the best design", ["target λ", "element", "phase error [rad]",
                                                          "relative amplitude error [1]"], rows)


def eigenvalue_table(match):
    rows = [[f"{t['target'].real:.5g}{t['target'].imag:+.5g}j", f"{t['achieved'].real:.5g}{t['achieved'].imag:+.5g}j",
             t["error"]] for t in match.targets]
    return Table("Eigenvalue match of the best design", ["specified λ", "achieved λ", "|error| [1/s]"], rows)


def parameter_table(best):
    model = best.get("model")
    units = model.get("units") if model is not None else None
    params = best.at("parameters")
    rows = [[k, params.number(k), units.string(k, "") if units is not None else ""] for k in params.keys()]
    return Table("Best design: optimised parameters and gains", ["parameter", "value", "unit"], rows)


def render(ctx):
    r = ctx.result
    c = Configuration(r)
    q = c.quantiles
    summary = [("formulation", c.formulation), ("backend", c.backend), ("norm", c.norm), ("φ [1/s]", c.phi),
               ("trials", c.trials_count), ("J_comp min", q["min"]), ("J_comp median", q["median"]),
               ("φ met (fraction of trials)", r.at("summary").number("phi_met_fraction", None)),
               ("design variables", len(r.get("design_variables") or []) if r.has("design_variables") else None)]
    rep = Report(f"optimize — {c.formulation} formulation, {c.backend}", ctx.meta, summary)
    best = r.get("best")
    if best is None:
        rep.notes.append("No trial produced a design (see the outcome table).")
    else:
        states = None
        model = best.get("model")
        if model is not None and model.has("states"):
            states = len(model.at("states"))
        diag = best.at("diagnostics")
        if states is None:
            states = len(diag.at("targets").at(0).at("achieved_eigenvector")) if len(diag.at("targets")) else 0
        match = Match(diag, states)
        sec = rep.add(Section(f"Best design (trial {best.integer('trial', -1)}, {best.string('status', '?')})",
                              f"J_comp = {best.number('j_comp', float('nan')):.4g}; largest unspecified real part "
                              f"{best.number('max_unspecified_real', float('nan')):.4g} 1/s against φ = {c.phi}."))
        sec.figures.append(eigenvalue_figure(ctx.outdir, match))
        if match.targets:
            sec.figures.append(eigenvector_figure(ctx.outdir, match))
        sec.tables += [eigenvalue_table(match), match_table(match), parameter_table(best)]
    rep.add(Section("Monte Carlo trials", figures=[jcomp_figure(ctx.outdir, "optimize_jcomp", [c])],
                    tables=[outcome_table([c])]))
    if not c.trials:
        rep.notes.append("The result lists no individual trials (the job did not ask for them): the box "
                         "plot is drawn from the summary's quartiles and the outcome table from the status counts.")
    return rep
