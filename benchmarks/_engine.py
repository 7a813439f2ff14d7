"""The few engine calls the benchmarks make, written once against the engine's current API
(the one verb ``continuation``; the older function-per-kind API is used if that is what is
installed), so that the benchmark scripts keep working while the engine's surface changes."""

from __future__ import annotations

import math

import numpy as np

try:
    from reduced_model.problem import MLGProblem
except ImportError:  # pragma: no cover - older layout
    from continuation import MLGProblem

try:
    from continuation import continuation as _continuation
except ImportError:  # pragma: no cover - older API
    _continuation = None

from continuation.equilibria import locate_hopf

__all__ = ["MLGProblem", "equilibria", "hopf_near", "cycles_from_hopf", "special_points",
           "settings"]


def settings(**kw):
    """ContinuationSettings of the engine (cycle mesh ``ntst``/``ncol`` included)."""
    if _continuation is not None:
        from continuation import ContinuationSettings
        return ContinuationSettings(**kw)
    from continuation.palc import ContinuationSettings  # pragma: no cover
    kw = {k: v for k, v in kw.items() if k not in ("ntst", "ncol")}
    return ContinuationSettings(**kw)


def equilibria(prob, x0: np.ndarray, p: np.ndarray, param: str, labels: bool = True, **kw):
    """The equilibrium branch (with its Hopf points located; ``labels=False``: without the
    problem's mode labels of each Hopf point, the work AUTO does)."""
    if _continuation is not None:
        return _continuation(prob, np.asarray(x0, float), p, param, settings=settings(**kw),
                             labels=labels)
    from continuation import continue_equilibria  # pragma: no cover
    return continue_equilibria(prob, x0, p, param, settings=settings(**kw))


def hopf_near(prob, x0: np.ndarray, p: np.ndarray, param: str):
    """The Hopf point located by Newton from (x0, p)."""
    return locate_hopf(prob, np.asarray(x0, float), p, param)


def cycles_from_hopf(prob, h, p: np.ndarray, param: str, *, ntst: int = 40, ncol: int = 4,
                     **kw):
    """The cycle branch born at the Hopf point ``h``."""
    if _continuation is not None:
        return _continuation(h, settings=settings(ntst=ntst, ncol=ncol, **kw), problem=prob)
    from continuation.cycles import (CycleSettings,  # pragma: no cover
                                                   continue_cycles_from_hopf)
    return continue_cycles_from_hopf(prob, h, p, param, settings=settings(**kw),
                                     cycle_settings=CycleSettings(ntst=ntst, ncol=ncol))


def special_points(br) -> list[dict]:
    """type, parameter, period (and the multipliers of TR points) of a branch's special
    points."""
    out = []
    for s in br.special_points:
        d = {"type": s.type, "v": float(s.param)}
        per = getattr(s, "period", None)
        if per is None and hasattr(s, "data") and "omega" in s.data:  # pragma: no cover
            per = 2 * math.pi / s.data["omega"]
        d["period"] = None if per is None or not math.isfinite(per) else float(per)
        mu = getattr(s, "multipliers", None)
        if mu is None and hasattr(s, "data"):  # pragma: no cover
            mu = s.data.get("multipliers")
        if mu is not None and np.size(mu):
            d["multipliers"] = np.asarray(mu)
        out.append(d)
    return out
