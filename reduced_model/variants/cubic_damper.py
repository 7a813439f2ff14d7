"""The reduced model plus a cubic torsional damper T = -c3 w^3 [N m] (w = psi' + beta' sin(p)
[rad/s], c3 [N m s^3/rad^3]) acting as the linear one: M_ext_psi = T, M_ext_beta = sin(p) T.
f is affine in them: f = f0 + T (f1 - f0), f1 at M_ext_psi = 1, M_ext_beta = sin(p) N m (see
docs/architecture.md). At straight rolling w = 0 = dT/dx: the reduced model's Hopf points."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from gear.parameters import Parameters, validate_operating_point
from gear.timeseries import SimulationResult, SimulationStats, initial_state

from ..equations import rhs_jac_many_kernel, rhs_many_kernel
from ..errors import ConvergenceError, ParameterError
from ..kernel_layout import IDX_MEXT, K_INDEX
from ..model import ISOLA_SAMPLE_RATE, ReducedModel
from ..problem import MLGProblem

__all__ = ["CubicDamperModel", "CubicDamperProblem"]


class CubicDamperProblem(MLGProblem):
    """:class:`MLGProblem` plus the torque T = -c3 w^3 (c3 [N m s^3/rad^3])."""

    def __init__(self, params: Parameters | None = None, c3: float = 0.0, **kw) -> None:
        super().__init__(params, **kw)
        self.c3 = float(c3)

    def _kernels(self, X: np.ndarray, p: np.ndarray):
        """X (N, 7) as a C array, the kernel vectors k0, k1, T (N,) [N m], dT/dx (N, 7)."""
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        k0 = self._k(p)
        k1, s = k0.copy(), k0[K_INDEX["sin_p"]]
        k1[[IDX_MEXT[0], IDX_MEXT[2]]] += (1.0, s)
        w = X[:, 3] + s * X[:, 5]
        dT = np.zeros_like(X)
        dT[:, 3], dT[:, 5] = -3.0 * self.c3 * w ** 2, -3.0 * self.c3 * s * w ** 2
        return X, k0, k1, -self.c3 * w ** 3, dT

    def f(self, X: np.ndarray, p: np.ndarray) -> np.ndarray:
        X, k0, k1, T, _ = self._kernels(X, p)
        f0, f1 = np.empty_like(X), np.empty_like(X)
        rhs_many_kernel(X, k0, f0)
        rhs_many_kernel(X, k1, f1)
        return f0 + T[:, None] * (f1 - f0)

    def _all(self, X: np.ndarray, p: np.ndarray):
        """f, df/dx, df/d(V, Fz): every other evaluation of MLGProblem goes through this."""
        X, k0, k1, T, dT = self._kernels(X, p)
        (f0, J0, P0), (f1, J1, P1) = [(np.empty((len(X), 7)), np.empty((len(X), 7, 7)),
                                       np.empty((len(X), 7, 2))) for _ in range(2)]
        rhs_jac_many_kernel(X, k0, f0, J0, P0)
        rhs_jac_many_kernel(X, k1, f1, J1, P1)
        d, T3 = f1 - f0, T[:, None, None]
        return (f0 + T[:, None] * d, J0 + T3 * (J1 - J0) + d[:, :, None] * dT[:, None, :],
                P0 + T3 * (P1 - P0))


class CubicDamperModel(ReducedModel):
    """The protocol: straight rolling and linear analysis inherited, simulations the variant's."""
    name = "cubic-damper"

    def __init__(self, c3: float = 0.0) -> None:
        if not (isinstance(c3, (int, float)) and math.isfinite(c3) and 0.0 <= c3 <= 1e6):
            raise ParameterError(f"c3 = {c3!r} N m s^3/rad^3 is outside the range [0, 1e6]")
        self.c3 = float(c3)

    def describe(self) -> str:
        return f"reduced model, cubic torsional damper c3 = {self.c3:g} N m s^3/rad^3"

    def problem(self, params: Parameters) -> CubicDamperProblem:
        return CubicDamperProblem(params, c3=self.c3)

    def simulate(self, params: Parameters, V: float, Fz: float, t_end: float, init=None,
                 impulses=(), progress: bool = False, *, x0=None, sample_rate: float = 1000.0,
                 rtol: float = 1e-9, atol: float = 1e-11) -> SimulationResult:
        """``t_end`` [s] from straight rolling + ``init`` (psi + 1 deg) or x0, DOP853 on f."""
        V, Fz = validate_operating_point(V, Fz)
        if impulses or not (math.isfinite(t_end) and t_end > 0.0):
            raise ParameterError(f"t_end = {t_end!r} s: give t_end in (0, inf) s, no impulses")
        prob = self.problem(params)
        p = prob.with_values(V=V, Fz=Fz)
        base = prob.straight_rolling(p) if x0 is None else np.asarray(x0, dtype=float)
        x = initial_state(base, init if (init is not None or x0 is not None) else {"psi": 1.0})
        t = np.arange(math.floor(t_end * sample_rate + 1e-9) + 1) / sample_rate
        sol = solve_ivp(lambda _t, z: prob.f(z, p)[0], (0.0, float(t[-1])), x, method="DOP853",
                        t_eval=t, rtol=rtol, atol=atol)
        if sol.status != 0:
            raise ConvergenceError(f"DOP853: {sol.message}", where=f"V = {V:g} m/s, Fz = {Fz:g} N")
        return SimulationResult(t=t, x=sol.y.T.copy(), params=params, V=V, Fz=Fz, model=self.name,
                                stats=SimulationStats("DOP853", rtol, atol, n_fev=int(sol.nfev)))

    def probe(self, params: Parameters, V: float, Fz: float, duration: float, *, init=None,
              x0=None) -> SimulationResult:    # the isola search's run: 2000 samples/s
        return self.simulate(params, V, Fz, duration, init=init, x0=x0,
                             sample_rate=ISOLA_SAMPLE_RATE)
