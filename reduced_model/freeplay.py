"""The exact deadzone of the torsion link's freeplay in the reduced model's simulations: the
kernel vector of each region and the integration that switches between them at located
events. The freeplay law itself, shared by both models, is :mod:`gear.freeplay`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["integrate_deadzone", "region_kernel_vector"]


def region_kernel_vector(k: np.ndarray, region: int) -> np.ndarray:
    """The kernel vector of one region of the exact deadzone (eps = 0), for the generated
    (linear-spring) kernels: inside (region 0) the torsion spring is absent (k_psi = 0);
    above (+1) and below (-1) it is the linear spring shifted by the constant moment
    +-k_psi d, added to the external moments on psi and (times sin p) on beta. Each region's
    right-hand side is smooth (the spring law continued beyond the region's edges), so an
    integrator that switches at located events |psi_s| = d integrates a smooth field between
    them."""
    from .kernel_layout import IDX_FREEPLAY, IDX_MEXT, K_INDEX

    kk = np.array(k, dtype=float)
    d = float(kk[IDX_FREEPLAY[0]])
    kk[IDX_FREEPLAY[0]] = kk[IDX_FREEPLAY[1]] = 0.0
    if region == 0:
        kk[K_INDEX["k_psi"]] = 0.0
    else:
        m = region * kk[K_INDEX["k_psi"]] * d
        kk[IDX_MEXT[0]] += m
        kk[IDX_MEXT[2]] += kk[K_INDEX["sin_p"]] * m
    return kk


def _region_of(x: np.ndarray, xdot: np.ndarray, sin_p: float, d: float) -> int:
    ps = x[0] + x[2] * sin_p
    if ps > d:
        return 1
    if ps < -d:
        return -1
    if ps == d and xdot[0] + xdot[2] * sin_p > 0.0:
        return 1
    if ps == -d and xdot[0] + xdot[2] * sin_p < 0.0:
        return -1
    return 0


def integrate_deadzone(k: np.ndarray, x: np.ndarray, a: float, b: float, t_out: np.ndarray,
                       y: np.ndarray, lo: int, method: str, rtol: float, atol: float,
                       max_events: int = 1_000_000) -> tuple[np.ndarray, int, int, int]:
    """Integrate the exact deadzone (d > 0, eps = 0 in k) from (a, x) to b with
    ``scipy.integrate.solve_ivp``, switching the spring law at located events
    psi_s = +-d (psi_s = psi + beta sin p); the samples at ``t_out`` go to
    ``y[lo:lo + len(t_out)]``.

    Parameters
    ----------
    k : ndarray
        Kernel vector with the freeplay entries (d > 0, eps = 0) [rad].
    x : ndarray (7,)
        State at t = a.
    a, b : float
        Time span [s].
    method : str
        A ``solve_ivp`` method ('dopri5' means 'DOP853'); implicit ones get the exact
        Jacobian of each region.

    Returns
    -------
    (x_end, n_fev, n_steps, n_events)
    """
    from scipy.integrate import solve_ivp

    from .equations import rhs_jac_kernel, rhs_kernel
    from .errors import ConvergenceError
    from .kernel_layout import IDX_FREEPLAY, K_INDEX

    meth = "DOP853" if method == "dopri5" else method
    d = float(k[IDX_FREEPLAY[0]])
    sin_p = float(k[K_INDEX["sin_p"]])
    ks = {r: region_kernel_vector(k, r) for r in (-1, 0, 1)}
    x = np.array(x, dtype=float)
    f0 = np.empty(7)
    rhs_kernel(x, k, f0)
    region = _region_of(x, f0, sin_p, d)
    t = float(a)
    n_fev = n_steps = n_events = 0
    j = 0
    while True:
        kr = ks[region]

        def fun(_t: float, z: np.ndarray, kr: np.ndarray = kr) -> np.ndarray:
            out = np.empty(7)
            rhs_kernel(z, kr, out)
            return out

        def jac(_t: float, z: np.ndarray, kr: np.ndarray = kr) -> np.ndarray:
            out, J, Jp = np.empty(7), np.empty((7, 7)), np.empty((7, 2))
            rhs_jac_kernel(z, kr, out, J, Jp)
            return J

        events = []
        if region >= 0:     # leaving the upper region downwards, or reaching it from inside
            def up(_t: float, z: np.ndarray) -> float:
                return z[0] + z[2] * sin_p - d
            up.terminal, up.direction = True, (-1.0 if region == 1 else 1.0)
            events.append(up)
        if region <= 0:
            def down(_t: float, z: np.ndarray) -> float:
                return z[0] + z[2] * sin_p + d
            down.terminal, down.direction = True, (1.0 if region == -1 else -1.0)
            events.append(down)
        kw = {"jac": jac} if meth in ("Radau", "BDF", "LSODA") else {}
        sol = solve_ivp(fun, (t, b), x, method=meth, dense_output=True, rtol=rtol, atol=atol,
                        events=events, **kw)
        if sol.status == -1:
            raise ConvergenceError(f"solve_ivp ({meth}) failed in the deadzone region "
                                   f"{region:+d}: {sol.message}", where=f"t = {t:g} s")
        n_fev += int(sol.nfev)
        n_steps += int(sol.t.size - 1)
        t_end = float(sol.t[-1])
        # samples in [t, t_end] (the last segment includes b)
        j_hi = j
        while j_hi < t_out.size and (t_out[j_hi] <= t_end or sol.status == 0):
            j_hi += 1
        if j_hi > j:
            y[lo + j:lo + j_hi] = sol.sol(t_out[j:j_hi]).T
        j = j_hi
        x = np.array(sol.y[:, -1])
        if sol.status == 0:
            return x, n_fev, n_steps, n_events
        # a located switch: which edge, and to which side
        n_events += 1
        if n_events > max_events:
            raise ConvergenceError(f"more than {max_events} deadzone switches in "
                                   f"[{a:g}, {b:g}] s (grazing contact?)", where=f"t = {t_end:g} s")
        ps = x[0] + x[2] * sin_p
        if region == 0:
            region = 1 if ps > 0.0 else -1
        else:
            region = 0
        t = t_end
        if t >= b:
            return x, n_fev, n_steps, n_events
