"""A cheap Jacobian for the multibody gear: the kinematic tree's derivatives compiled, the
residual Exudyn's.

:class:`TreeJacobian` evaluates the same rigid-body system as the Exudyn model of a
:class:`~multibody.build.GearModel` - the same joint transformations and offsets, link
masses, centres of mass and inertia tensors, joint springs and dampers (with the torsion
link's freeplay law, whose own derivative is exact), tyre kernel and constants, read from
the built model at every call - as compiled code (:mod:`multibody._tree`), and differences
*that* for the state Jacobian and the derivatives in V and Fz, with the stencils of :class:`multibody.rhs.ReducedRHS`. One state Jacobian
(23 evaluations) costs a few microseconds instead of 23 Exudyn evaluations (~0.5 ms).

What stays Exudyn's: the right-hand side. :meth:`MultibodyProblem.f_fx` returns Exudyn's f
(:meth:`ReducedRHS.f`) with this Jacobian, and the residual of every corrector step is
Exudyn's, so a converged orbit is the multibody model's own to the corrector's tolerance;
the Jacobian only steers Newton's method and gives the Floquet multipliers and tangents.
:meth:`TreeJacobian.agrees` compares the compiled right-hand side with Exudyn's at the
states of each call; where they differ by more than :data:`AGREEMENT_TOL` (a model change
that this module does not know about, e.g. a new force law in the Exudyn system) the problem
falls back to differencing Exudyn (:class:`multibody.rhs.ReducedRHS.f_fx`).
"""

from __future__ import annotations

import numpy as np

from ._tree import tree_f, tree_f_fx, tree_fp, tree_rk4
from .build import GearModel
from .rhs import ANGLE_STEP, LAMBDA_STEP, RATE_STEP

__all__ = ["AGREEMENT_TOL", "ROUNDING_STEPS", "TreeJacobian"]

#: Largest accepted difference between the compiled tree's and Exudyn's right-hand sides,
#: per component relative to that component's largest magnitude over the states of a call
#: (floor 1 in SI units). Measured: about 1e-15 (rounding).
AGREEMENT_TOL = 1e-10

#: Relative changes of one state component by which :meth:`TreeJacobian.agrees` measures
#: the right-hand side's rounding sensitivity: a few units in the last place, and up to 1e-12
#: (where f is dominated by rounding noise, a change of a few ulps may miss its jumps; where
#: it is not, a 1e-12 change moves f by ~1e-12 of itself, below :data:`AGREEMENT_TOL`).
ROUNDING_STEPS = (4.0 * np.finfo(float).eps, 1e-13, 1e-12)


class TreeJacobian:
    """Compiled kinematic-tree evaluation of a built :class:`GearModel` (see module).

    Parameters
    ----------
    model : GearModel
        The built model; its parameters, operating point and joint loads are read at each
        call.
    """

    def __init__(self, model: GearModel) -> None:
        self.model = model
        g = model.geometry
        self._T = np.ascontiguousarray([np.asarray(T, dtype=float)
                                        for T in g.joint_transformations()])
        self._o = np.ascontiguousarray([np.asarray(v, dtype=float) for v in g.joint_offsets()])
        self._parent = np.array([-1, 0, 1, 2, 2], dtype=np.int64)
        links = model.masses.links
        self._I = np.ascontiguousarray([np.asarray(lk.inertia, dtype=float) for lk in links])
        self._com = np.ascontiguousarray([np.asarray(lk.com, dtype=float) for lk in links])
        self._mass = np.array([float(lk.mass) for lk in links])
        anc = np.zeros((5, 5), dtype=np.bool_)
        for i in range(5):
            j = i
            while j >= 0:
                anc[i, j] = True
                j = int(self._parent[j])
        self._anc = anc
        self._sin_p = float(g.sin_p)
        self._ub = np.asarray(g.u_beta, dtype=float).copy()
        self._pd_key: object = None
        self._P = np.zeros(5)
        self._D = np.zeros(5)
        self._fpl = np.zeros(4)

    def _args(self) -> tuple:
        m = self.model
        prm = m.params
        if self._pd_key is not prm:
            self._P[:3] = (prm.k_beta, prm.k_delta, prm.k_psi)
            self._D[:3] = (prm.c_beta, prm.c_delta, prm.c_psi)
            # the torsion link's freeplay law (as TyreLoads.joint_forces; off: all zero)
            self._fpl[:] = ((prm.freeplay_psi_rad, prm.freeplay_smoothing_rad, prm.k_psi, 1.0)
                            if prm.has_freeplay else 0.0)
            self._pd_key = prm
        jl = np.asarray(m.tyre.joint_load, dtype=float)
        return (self._T, self._o, self._parent, self._I, self._com, self._mass, self._anc,
                self._P, self._D, jl, self._sin_p, self._ub, float(m.spin_rate()),
                m.tyre.constants, self._fpl)

    @property
    def applicable(self) -> bool:
        """False where the compiled tree does not model the Exudyn system's state: the ground
        switched off (:attr:`TyreLoads.ground`)."""
        return bool(self.model.tyre.ground)

    def f(self, Y: np.ndarray) -> np.ndarray:
        """The compiled right-hand side (N, 7) at reduced states Y (N, 7)."""
        Y = np.ascontiguousarray(np.atleast_2d(Y), dtype=float)
        F = np.empty_like(Y)
        tree_f(Y, *self._args(), F)
        return F

    def f_fx(self, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The compiled right-hand side (N, 7) and its state Jacobian (N, 7, 7)."""
        Y = np.ascontiguousarray(np.atleast_2d(Y), dtype=float)
        N = Y.shape[0]
        F = np.empty((N, 7))
        J = np.empty((N, 7, 7))
        tree_f_fx(Y, *self._args(), RATE_STEP, LAMBDA_STEP, ANGLE_STEP, F, J)
        return F, J

    def fp(self, Y: np.ndarray, which: int, step: float) -> np.ndarray:
        """Derivative (N, 7) along V (``which`` = 0, fourth-order stencil of ``step`` m/s) or
        Fz (``which`` = 1, one-sided, ``step`` N; exact)."""
        Y = np.ascontiguousarray(np.atleast_2d(Y), dtype=float)
        Fp = np.empty_like(Y)
        m = self.model
        r_spin = 1.0 / m.params.r if m.gyroscopic else 0.0
        tree_fp(Y, *self._args(), int(which), float(step), r_spin, Fp)
        return Fp

    def rk4(self, y0: np.ndarray, h: float, n_steps: int, every: int
            ) -> tuple[np.ndarray, np.ndarray, int]:
        """``n_steps`` classical RK4 steps of ``h`` [s] of the compiled right-hand side from
        the reduced state y0 (7,).

        Returns
        -------
        (X, y_end, taken)
            The state after every ``every`` steps (rows), the last state (7,) and the steps
            taken (fewer than ``n_steps`` if the state stopped being finite; y_end is then
            that non-finite state).
        """
        X = np.empty((int(n_steps) // int(every), 7))
        y_end = np.empty(7)
        taken = tree_rk4(np.ascontiguousarray(y0, dtype=float), float(h), int(n_steps),
                         int(every), *self._args(), X, y_end)
        return X[:taken // int(every)], y_end, int(taken)

    def agrees(self, F_tree: np.ndarray, F_exudyn: np.ndarray, X: np.ndarray | None = None,
               tol: float = AGREEMENT_TOL) -> bool:
        """Whether two right-hand sides (N, 7) agree to ``tol`` per component, relative to
        the component's largest magnitude over the N states (floor 1).

        With the states X (N, 7), a state where they do not is accepted if the difference is
        within ten times the right-hand side's own rounding sensitivity there: the largest
        change of the compiled f when one state component moves by a few units in the last
        place or up to 1e-12 of itself (:data:`ROUNDING_STEPS`). On a corrector iterate at
        psi = -113 deg, beta = -93 deg (the wheel lying nearly flat; the tyre's contact
        geometry divides by sqrt(1 - a_z^2), a_z the axle's vertical component - the likely
        cause) a change of psi by 1e-15 of itself moved f by 1.1e-8 of itself, and the two
        codes' right-hand sides differed by 2.2e-8; a force law that the compiled tree does
        not know differs by far more than that.
        """
        F_tree = np.asarray(F_tree, dtype=float)
        F_exudyn = np.asarray(F_exudyn, dtype=float)
        scale = np.maximum(np.max(np.abs(F_exudyn), axis=0), 1.0)
        diff = np.abs(F_tree - F_exudyn)
        if bool(np.all(np.max(diff, axis=0) <= tol * scale)):
            return True
        if X is None:
            return False
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        rows = np.flatnonzero(np.any(diff > tol * scale, axis=1))
        if not np.all(np.isfinite(diff[rows])):
            return False
        Xr = X[rows]
        sens = np.zeros((rows.size, 7))
        for k in range(7):
            for step in ROUNDING_STEPS:
                for sign in (1.0, -1.0):
                    Xp = Xr.copy()
                    Xp[:, k] *= 1.0 + sign * step
                    sens = np.maximum(sens, np.abs(self.f(Xp) - F_tree[rows]))
        return bool(np.all(diff[rows] <= tol * scale + 10.0 * sens))
