"""The engineer's answer, first on the report's page: per configuration (a slice of the
paper), each model's Hopf speeds, its V intervals of stable shimmy by type and the
multistable interval, beside the paper's published numbers
(:mod:`reduced_model.paper_numbers`)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from reduced_model.paper_numbers import paper_number

from .metrics import REFERENCE_MODEL
from .words import fz_words, mu_words

__all__ = ["PAPER_INTERVALS", "SHIMMY_TYPES", "answer_table", "quick_answer_table"]

#: The shimmy types, in the order of the answer table's columns.
SHIMMY_TYPES = ("psi", "delta", "beta")
#: The paper's keys of the multistable interval of each slice (left end, right end).
PAPER_INTERVALS = {"Fig. 9b": ("fig9b.bistable.left", "fig9b.bistable.right"),
                   "Fig. 13": ("fig13.tristable.left", "fig13.tristable.right")}


def _paper(slice_name: str) -> dict:
    keys = PAPER_INTERVALS.get(slice_name)
    if keys is None:
        return {"interval": None, "printed": None, "where": "not in the paper"}
    lo, hi = (paper_number(k) for k in keys)
    return {"interval": [lo.value, hi.value], "printed": [lo.printed, hi.printed],
            "where": lo.where, "keys": list(keys),
            "hopf": "shown only in the figure (no number in the text)"}


def answer_table(res, slices: Sequence, hopf_pairs: Sequence = ()) -> dict:
    """The answer table from the diagram section's results.

    Returns
    -------
    dict
        ``{"slices": [{"slice", "where", "mu", "Fz", "interval_name", "interval_types",
        "paper": {...}, "models": [{"model", "kind", "hopf" [m/s], "stable": {type: [[a, b],
        ...]} [m/s], "interval": [a, b] or None [m/s], "status", "message"}]}],
        "hopf": ...}`` (``hopf``: as :func:`quick_answer_table`).
    """
    out = []
    for spec in slices:
        rows = []
        for model, kind in res.models:
            o = res.slice_of(model, spec.name)
            if o is None:
                continue
            stable = {t: [[float(a), float(b)] for a, b, d in o.stable if d == t]
                      for t in SHIMMY_TYPES}
            iv = o.common_interval(spec.interval)
            rows.append({"model": model, "kind": kind, "hopf": [float(v) for v in o.hopf],
                         "stable": stable, "interval": None if iv is None else
                         [float(iv[0]), float(iv[1])], "status": o.status,
                         "message": o.message})
        out.append({"slice": spec.name, "where": spec.where, "mu": spec.mu, "Fz": spec.Fz,
                    "interval_name": spec.interval_name,
                    "interval_types": list(spec.interval), "v_window": [spec.v_min, spec.v_max],
                    "paper": _paper(spec.name), "models": rows})
    q = quick_answer_table(hopf_pairs, sorted({p.mu for p in hopf_pairs}),
                           sorted({p.Fz for p in hopf_pairs}))
    return {"slices": out, "hopf": q["hopf"]}


def quick_answer_table(hopf_pairs: Sequence, mu_list: Sequence[float],
                       fz_list: Sequence[float]) -> dict:
    """Hopf speeds of every model on the Hopf comparison's slices (the quick report's answer:
    no stable-shimmy intervals, which need the diagram section).

    Returns
    -------
    dict
        ``{"slices": [], "hopf": [{"mu", "Fz", "where", "models": {model: [V, ...]}}]}``.
    """
    rows = []
    for mu in mu_list:
        for Fz in fz_list:
            sel = [p for p in hopf_pairs if p.mu == mu and p.Fz == Fz]
            if not sel:
                continue
            models: dict[str, list[float]] = {
                REFERENCE_MODEL: sorted({round(p.v_reference, 12) for p in sel
                                         if math.isfinite(p.v_reference)})}
            for p in sel:
                if math.isfinite(p.v_value):
                    models.setdefault(p.model, []).append(float(p.v_value))
            rows.append({"mu": mu, "Fz": Fz, "where": f"{mu_words(mu)}, {fz_words(Fz)}",
                         "models": {m: sorted(set(v)) for m, v in models.items()}})
    return {"slices": [], "hopf": rows}
