"""Fast right-hand side and exact Jacobians of the reduced model.

The kernels are generated from the symbolic model (:mod:`reduced_model.codegen`) and compiled
with numba on first use (cached on disk afterwards). :class:`MLGSystem` binds a
:class:`Parameters` set to them and offers

* ``f(x, V, Fz)`` - the right-hand side, one state (7,) or many states (N, 7);
* ``jacobian(x, V, Fz)`` - df/dx, and ``jacobian_params`` - df/d(V, Fz), both exact;
* ``k(V, Fz)`` - the flat kernel vector, for callers that loop in compiled code.

The model-form options of :class:`Parameters` (``psi_s``, ``equations``) are switch entries of
that vector (:mod:`reduced_model.kernel_layout`), so every caller of the kernels - the
integrator, Newton's method for straight rolling, the continuation problem - follows them with
no dispatch of its own.

Units: angles [rad], rates [rad/s], lambda [m], V [m/s], Fz [N], time [s].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from continuation.kernels import bordered_solve, chord_rhs, chord_update
from gear.geometry import Geometry
from gear.parameters import Parameters, validate_operating_point

from . import _freeplay_kernels
from .errors import ParameterError
from .kernel_layout import IDX_FZ, IDX_MEXT, IDX_V, kernel_vector

__all__ = ["MLGSystem", "STATE_NAMES", "N_STATE", "rhs_kernel", "rhs_jac_kernel",
           "rhs_many_kernel", "rhs_jac_many_kernel", "rhs_jac_augmented_kernel",
           "hopf_jacobians_kernel", "augmented_newton_update"]

#: Names of the seven states, in order.
STATE_NAMES = ("psi", "delta", "beta", "psi_rate", "delta_rate", "beta_rate", "lambda")
N_STATE = 7

# (a cached caller of the generated kernels is compiled again after they change: numba's
# cache of this package is stamped with its sources, the gear's and the engine's -
# continuation.kernel_cache, registered in reduced_model/__init__)

#: f(x, k, out) and f, df/dx, df/d(V, Fz) (x, k, out, jac, jac_p): the generated kernels, with
#: the torsion link's freeplay where k has one (:mod:`reduced_model._freeplay_kernels`; with
#: d = eps = 0 exactly the generated kernels' arithmetic).
rhs_kernel = _freeplay_kernels.rhs
rhs_jac_kernel = _freeplay_kernels.rhs_jac


@numba.njit(cache=True)
def rhs_many_kernel(X: np.ndarray, k: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """f at many states X (N, 7) into out (N, 7)."""
    for i in range(X.shape[0]):
        rhs_kernel(X[i], k, out[i])


@numba.njit(cache=True)
def rhs_jac_many_kernel(X: np.ndarray, k: np.ndarray, out: np.ndarray, jac: np.ndarray,
                        jac_p: np.ndarray) -> None:  # pragma: no cover
    """f, df/dx and df/d(V, Fz) at many states X (N, 7)."""
    for i in range(X.shape[0]):
        rhs_jac_kernel(X[i], k, out[i], jac[i], jac_p[i])


@numba.njit(cache=True)
def hopf_jacobians_kernel(x: np.ndarray, k: np.ndarray, slot: int, hx: float, ha: float,
                          f: np.ndarray, Js: np.ndarray, fa: np.ndarray, J_plus: np.ndarray,
                          J_minus: np.ndarray) -> None:  # pragma: no cover
    """The derivatives of one Newton iteration on the Hopf system in k[slot] (0: V, 1: Fz):
    f (7,) and df/dk_slot (7,) at x; the state Jacobians Js (15, 7, 7) at x, x + hx e_j and
    x - hx e_j; J_plus, J_minus (7, 7) at x with k[slot] +- ha. The numbers of
    :func:`rhs_jac_many_kernel` at those states (k is left unchanged)."""
    X = np.empty((2 * N_STATE + 1, N_STATE))
    for j in range(N_STATE):
        X[0, j] = x[j]
    for r in range(N_STATE):
        for j in range(N_STATE):
            e = 1.0 if j == r else 0.0
            X[1 + r, j] = x[j] + hx * e
            X[1 + N_STATE + r, j] = x[j] - hx * e
    out = np.empty((2 * N_STATE + 1, N_STATE))
    jac_p = np.empty((2 * N_STATE + 1, N_STATE, 2))
    rhs_jac_many_kernel(X, k, out, Js, jac_p)
    for r in range(N_STATE):
        f[r] = out[0, r]
        fa[r] = jac_p[0, r, slot]
    kk = k.copy()
    for sign in range(2):
        kk[slot] = k[slot] + ha if sign == 0 else k[slot] - ha
        rhs_jac_many_kernel(X[:1], kk, out[:1], (J_plus if sign == 0 else J_minus)[None],
                            jac_p[:1])


@numba.njit(cache=True)
def rhs_jac_augmented_kernel(y: np.ndarray, k: np.ndarray, slot: int, out: np.ndarray,
                             aug: np.ndarray) -> None:  # pragma: no cover
    """f and the augmented Jacobian [df/dx | df/dk_slot] at y = (x (7,), k_slot), slot 0 (V)
    or 1 (Fz): k[slot] is set to y[7] (k is changed in place); out (7,), aug (7, 8)."""
    k[slot] = y[N_STATE]
    jac = np.empty((N_STATE, N_STATE))
    jac_p = np.empty((N_STATE, 2))
    rhs_jac_kernel(y[:N_STATE], k, out, jac, jac_p)
    for r in range(N_STATE):
        for c in range(N_STATE):
            aug[r, c] = jac[r, c]
        aug[r, N_STATE] = jac_p[r, slot]


@numba.njit(cache=True)
def augmented_newton_update(y: np.ndarray, y_prev: np.ndarray, t: np.ndarray, w: np.ndarray,
                            ds: float, k: np.ndarray, slot: int, out: np.ndarray,
                            aug: np.ndarray, rhs: np.ndarray
                            ) -> tuple[float, float, bool]:  # pragma: no cover
    """One Newton iteration of the pseudo-arclength continuation of equilibria in k[slot]
    (0: V, 1: Fz), in one call: f and [f_x | f_slot] at y = (x, k_slot) into out (7,) and aug
    (7, 8) (:func:`rhs_jac_augmented_kernel`, k[slot] set to y[7]), the bordered system
    [aug; t^T] dy = (-f, ds - (w t) . (y - y_prev)) solved (unit arclength weights w, as the
    equilibrium branches have them; rhs (8,) is work), y += dy in place. Returns ``(upd, rel,
    finite)``: the update's sizes as palc's ``chord_update`` gives them, and False (y
    unchanged) where f is not finite - the arithmetic of palc's loop over the problem's
    evaluation, ``chord_rhs``, ``bordered_solve`` and ``chord_update``. Raises
    numpy.linalg.LinAlgError for a singular bordered matrix, as ``bordered_solve``."""
    rhs_jac_augmented_kernel(y, k, slot, out, aug)
    if not chord_rhs(out, w, t, y, y_prev, ds, rhs):
        return np.inf, np.inf, False
    upd, rel = chord_update(y, bordered_solve(aug, t, rhs), w)
    return upd, rel, True


def _as_states(x: np.ndarray) -> tuple[np.ndarray, bool]:
    arr = np.ascontiguousarray(x, dtype=np.float64)
    if arr.ndim == 1:
        if arr.shape[0] != N_STATE:
            raise ParameterError(f"state x must have {N_STATE} entries (psi, delta, beta, "
                                 f"psi', delta', beta', lambda), got shape {arr.shape}")
        return arr[None, :], True
    if arr.ndim != 2 or arr.shape[1] != N_STATE:
        raise ParameterError(f"states must have shape (N, {N_STATE}), got {arr.shape}")
    return arr, False


@dataclass(frozen=True)
class MLGSystem:
    """The reduced model (2.1)-(2.9) for one parameter set.

    Parameters
    ----------
    params : Parameters
        Table 1 values (and any variant).

    Examples
    --------
    >>> sys = MLGSystem(Parameters())
    >>> f = sys.f(np.zeros(7), V=40.0, Fz=2e5)
    """

    params: Parameters = field(default_factory=Parameters)
    geometry: Geometry = field(init=False, repr=False)
    _k0: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        geom = Geometry.from_parameters(self.params)
        object.__setattr__(self, "geometry", geom)
        object.__setattr__(self, "_k0", kernel_vector(geom, 1.0, 0.0))

    def k(self, V: float, Fz: float, M_ext: tuple[float, float, float] | None = None,
          *, check: bool = True) -> np.ndarray:
        """Flat kernel parameter vector for (V [m/s], Fz [N]) and external moments [N m]."""
        if check:
            V, Fz = validate_operating_point(V, Fz)
        k = self._k0.copy()
        k[IDX_V] = V
        k[IDX_FZ] = Fz
        if M_ext is not None:
            for i, m in zip(IDX_MEXT, M_ext):
                k[i] = m
        return k

    def f(self, x: np.ndarray, V: float, Fz: float) -> np.ndarray:
        """Right-hand side at one state (7,) or many states (N, 7); same shape as ``x``."""
        X, single = _as_states(x)
        out = np.empty_like(X)
        rhs_many_kernel(X, self.k(V, Fz), out)
        return out[0] if single else out

    def f_and_jacobians(self, x: np.ndarray, V: float, Fz: float
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(f, df/dx, df/d(V, Fz))``, shapes (7,), (7, 7), (7, 2) - or with a leading N."""
        X, single = _as_states(x)
        n = X.shape[0]
        out = np.empty((n, N_STATE))
        jac = np.empty((n, N_STATE, N_STATE))
        jac_p = np.empty((n, N_STATE, 2))
        rhs_jac_many_kernel(X, self.k(V, Fz), out, jac, jac_p)
        if single:
            return out[0], jac[0], jac_p[0]
        return out, jac, jac_p

    def jacobian(self, x: np.ndarray, V: float, Fz: float) -> np.ndarray:
        """Exact state Jacobian df/dx, (7, 7) or (N, 7, 7)."""
        return self.f_and_jacobians(x, V, Fz)[1]

    def jacobian_params(self, x: np.ndarray, V: float, Fz: float) -> np.ndarray:
        """Exact derivatives df/dV (column 0) and df/dFz (column 1), (7, 2) or (N, 7, 2)."""
        return self.f_and_jacobians(x, V, Fz)[2]

    def with_params(self, **changes: float | str) -> "MLGSystem":
        """A system for ``params.replace(**changes)``."""
        return MLGSystem(self.params.replace(**changes))
