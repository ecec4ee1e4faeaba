"""The page over several results: links to each result's own page, and for optimize results the
comparison across configurations the thesis makes in Fig. 31 and Table III."""

import os

from modeshaper_report.kinds import optimize, shapeability
from modeshaper_report.page import Report, Section, Table


def _labels(configs, stems):
    """formulation / backend per configuration, with the file name when two would collide."""
    labels = [c.label for c in configs]
    for i, lab in enumerate(labels):
        if labels.count(lab) > 1:
            configs[i].label = f"{lab} ({stems[i]})"


def build(entries, outdir):
    """``entries``: (stem, kind, result Node, meta, page path, job spec or None) per result.
    Returns the Report."""
    rows = [[stem, kind, meta["engine_version"], meta["wall_time_s"], os.path.relpath(page, outdir)]
            for stem, kind, _, meta, page, _ in entries]
    meta = {"engine_version": ", ".join(sorted({e[3]["engine_version"] for e in entries})),
            "job_hash": f"{len(entries)} results", "wall_time_s": sum(e[3]["wall_time_s"] or 0 for e in entries),
            "seed": None}
    rep = Report(f"modeshaper study — {len(entries)} results", meta)
    rep.add(Section("Results", tables=[Table("One page per result", ["result", "kind", "engine", "wall time [s]", "page"],
                                             rows)]))
    opt = [(stem, r) for stem, kind, r, _, _, _ in entries if kind == "optimize"]
    if len(opt) >= 1:
        configs = [optimize.Configuration(r) for _, r in opt]
        _labels(configs, [s for s, _ in opt])
        rep.add(Section("Optimisation configurations compared",
                        "One box per optimize result, as the thesis compares strict/relaxed formulations, "
                        "gradient-based/free backends and tight/loose bounds.",
                        figures=[optimize.jcomp_figure(outdir, "study_jcomp", configs)],
                        tables=[optimize.outcome_table(configs)]))
    shapes = [(stem, r, spec) for stem, kind, r, _, _, spec in entries if kind == "shapeability"]
    if shapes:
        rows = []
        for stem, r, spec in shapes:
            sh = shapeability.Shape(r)
            rows.append([stem, shapeability.actuator_label(spec) or "(pass --job to name it)", sh.delta,
                         sh.eigenstates, sh.verdict, ", ".join(str(b) for b in sorted(sh.bottleneck))])
        rep.add(Section("Shapeability per actuator set", tables=[Table(
            "Degree of shapeability δ (eq. 113)", ["result", "actuator set", "δ", "Q", "verdict", "bottleneck rows"],
            rows)]))
    return rep
