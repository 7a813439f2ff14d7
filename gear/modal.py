"""What the eigen-analyses of straight rolling of every model share: the :class:`Mode` record,
the queries of an analysis (:class:`ModalAnalysisMixin`: stability, eigenvalues, the leading
mode, the CLI's JSON) and the mode-family algorithm (:func:`follow_modes_to_zero_load`: each
mode followed to Fz = 0, where the DoF decouple).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from continuation.errors import ConvergenceError

from .dof import check_measurable, dominant_dof, modal_participation

__all__ = ["ModalAnalysisMixin", "Mode", "families_unknown", "follow_modes_to_zero_load",
           "modes_of_jacobian"]


@dataclass(frozen=True)
class Mode:
    """One eigenvalue of straight rolling and its eigenvector.

    Attributes
    ----------
    eigenvalue : complex
        s [1/s].
    growth_rate : float
        Re s [1/s]; positive = unstable.
    freq_hz : float
        |Im s| / (2 pi) [Hz].
    damping_ratio : float
        -Re s / |s| (dimensionless).
    participation : dict
        Shares of psi, delta, beta and lambda (sum to 1): energy for an oscillatory mode,
        squared amplitude in slip-angle units for a real one
        (:func:`gear.dof.modal_participation`).
    dominant_dof : str
        'psi', 'delta', 'beta' or 'lambda' (tyre relaxation mode): the argmax of
        ``participation``.
    eigenvector : ndarray (7,) complex
        Normalised to unit 2-norm with its largest angle component real and positive.
    """

    eigenvalue: complex
    growth_rate: float
    freq_hz: float
    damping_ratio: float
    participation: dict[str, float]
    dominant_dof: str
    eigenvector: np.ndarray

    def summary(self) -> dict:
        """The JSON record of the CLI: re, im, freq_hz, dominant_dof and more."""
        return {"re": float(self.eigenvalue.real), "im": float(self.eigenvalue.imag),
                "freq_hz": self.freq_hz, "damping_ratio": self.damping_ratio,
                "dominant_dof": self.dominant_dof,
                "participation": dict(self.participation)}


def modes_of_jacobian(J: np.ndarray, weights, Fz: float, *,
                      fallback: int | None = None) -> tuple[Mode, ...]:
    """The modes of the Jacobian ``J`` of straight rolling at the vertical force Fz [N]: the
    one rule of every model.

    Sorted by decreasing growth rate (conjugate pairs adjacent, Im >= 0 first); each
    eigenvector rotated so that its largest angle component (psi, delta or beta: the first
    three states) is real and positive, then scaled to unit 2-norm; participation by
    :func:`gear.dof.modal_participation` with the parameters ``weights`` (stiffnesses,
    inertias [kg m^2], tyre constants), dominant DoF its argmax.

    Parameters
    ----------
    J : ndarray (n, n)
        df/dx at the equilibrium.
    weights : Parameters
        The parameters that weigh the participation.
    Fz : float
        Vertical force [N].
    fallback : int, optional
        The component made real and positive where the three angles of an eigenvector are
        all zero (None: the first angle, i.e. no rotation).
    """
    vals, vecs = np.linalg.eig(J)
    check_measurable(vals)
    order = sorted(range(len(vals)), key=lambda i: (-round(vals[i].real, 9), -vals[i].imag))
    modes = []
    for i in order:
        s = complex(vals[i])
        v = vecs[:, i].copy()
        if fallback is not None and not np.max(np.abs(v[:3])) > 0:
            j = fallback
        else:
            j = int(np.argmax(np.abs(v[:3])))
        if abs(v[j]) > 0:
            v = v * (abs(v[j]) / v[j])
        v = v / np.linalg.norm(v)
        part = modal_participation(s, v, weights, Fz)
        modes.append(Mode(eigenvalue=s, growth_rate=s.real, freq_hz=abs(s.imag) / (2 * math.pi),
                          damping_ratio=(-s.real / abs(s)) if abs(s) > 0 else 0.0,
                          participation=part, dominant_dof=dominant_dof(part),
                          eigenvector=v))
    return tuple(modes)


class ModalAnalysisMixin:
    """Queries shared by eigen-analyses of straight rolling (reduced and multibody models).

    Needs ``modes`` (tuple of :class:`Mode`, sorted by decreasing growth rate) and
    ``equilibrium`` (with ``x``, ``V``, ``Fz`` and ``params``).
    """

    modes: tuple[Mode, ...]

    @property
    def stable(self) -> bool:
        """True if every eigenvalue has a negative real part."""
        return all(m.growth_rate < 0.0 for m in self.modes)

    @property
    def eigenvalues(self) -> np.ndarray:
        """All eigenvalues [1/s], sorted as :attr:`modes`."""
        return np.array([m.eigenvalue for m in self.modes])

    def leading(self, dof: str | None = None) -> Mode:
        """The mode with the largest growth rate (optionally among one dominant DoF)."""
        for m in self.modes:
            if dof is None or m.dominant_dof == dof:
                return m
        raise KeyError(f"no mode dominated by {dof!r}")

    def oscillatory_modes(self) -> list[Mode]:
        """The modes with Im s > 0 (one per conjugate pair)."""
        return [m for m in self.modes if m.eigenvalue.imag > 0]

    def to_dict(self) -> dict:
        """The CLI's JSON object: ``equilibrium`` (7 floats), ``eigenvalues``, ``stable``."""
        eq = self.equilibrium  # type: ignore[attr-defined]
        return {"V": eq.V, "Fz": eq.Fz, "mu": eq.params.mu, "rho": eq.params.rho,
                "equilibrium": [float(v) for v in eq.x], "stable": self.stable,
                "eigenvalues": [m.summary() for m in self.modes]}



def families_unknown(exc: ConvergenceError, V: float, Fz: float, n_steps: int
                     ) -> ConvergenceError:
    """The error of a model's ``mode_families`` where straight rolling was lost (``exc``, its
    ``where`` naming the load) on the way from Fz [N] to 0 at V [m/s]: the families are
    unknown, and where it was lost (one message for every model)."""
    lost = f" at {exc.where}" if exc.where else ""
    return ConvergenceError(
        f"the mode families are unknown: a family is the DoF a mode descends from as the "
        f"load is taken off at fixed V, and straight rolling, followed from Fz = {Fz:g} N "
        f"towards 0 N in {n_steps} steps, was lost{lost} (the branch folds there, or the step "
        f"to it was too long: {str(exc).split(' (at ')[0]})",
        where=f"V = {V:g} m/s, Fz = {Fz:g} N")


def follow_modes_to_zero_load(linearise, Fz: float, eigenvalues: np.ndarray,
                              n_steps: int = 60, eigenpairs=None) -> list[str]:
    """The mode-family algorithm of :func:`mode_families` for any model.

    Parameters
    ----------
    linearise : callable
        ``linearise(Fz [N], x0) -> analysis`` with ``.eigenvalues``, ``.modes`` (each with
        ``eigenvalue``, unit-norm ``eigenvector`` and ``dominant_dof``) and
        ``.equilibrium.x``, at the fixed V of the question (x0: the previous equilibrium, or
        None).
    Fz : float
        Vertical force of the modes [N].
    eigenvalues : ndarray
        The eigenvalues to name [1/s].
    n_steps : int
        Steps from Fz to 0.
    eigenpairs : callable, optional
        ``eigenpairs(Fz [N], x0) -> (equilibrium x, eigenvalues, unit eigenvectors as rows)``:
        a cheaper linearisation for the steps between the first and the last (which need no
        labelled modes); ``linearise`` is used for all steps if omitted.

    Returns
    -------
    list of str
        'psi', 'delta', 'beta' or 'lambda' for every entry of ``eigenvalues``.
    """
    from scipy.optimize import linear_sum_assignment

    target = np.asarray(eigenvalues, dtype=complex)
    la = linearise(float(Fz), None)
    ev0 = la.eigenvalues
    _, cols = linear_sum_assignment(np.abs(target[:, None] - ev0[None, :]))
    vals = ev0[cols]
    vecs = np.array([la.modes[c].eigenvector for c in cols])
    x = la.equilibrium.x
    steps = np.linspace(Fz, 0.0, n_steps + 1)[1:]
    for k, fz in enumerate(steps):
        if eigenpairs is not None and k < steps.size - 1:
            x, ev, W = eigenpairs(float(fz), x)
        else:
            la = linearise(float(fz), x)
            x = la.equilibrium.x
            ev = la.eigenvalues
            W = np.array([m.eigenvector for m in la.modes])
        overlap = np.abs(np.conj(vecs) @ W.T)            # unit-norm eigenvectors
        dist = np.abs(vals[:, None] - ev[None, :]) / (1.0 + np.abs(vals[:, None]))
        _, cols = linear_sum_assignment((1.0 - overlap) + 0.1 * dist)
        vals, vecs = ev[cols], W[cols]
    fam = [m.dominant_dof for m in la.modes]
    index = {complex(m.eigenvalue): i for i, m in enumerate(la.modes)}
    return [fam[index[complex(s)]] for s in vals]
