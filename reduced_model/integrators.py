"""A compiled explicit Runge-Kutta integrator for the reduced model.

Dormand-Prince 5(4) with error control on the embedded 4th-order solution, first-same-as-last
reuse of the last stage, and the 4th-order continuous extension for output at any requested
times (so the output grid does not constrain the step size). Everything runs inside numba on
the generated right-hand side kernel, which is why a long simulation costs a small fraction of
``scipy.integrate.solve_ivp`` on a Python right-hand side (docs/performance.md).

The system is only mildly stiff (the tyre relaxation eigenvalue -V/L reaches about -1200 1/s
at V = 350 m/s, the c_lambda/V tyre damping grows as V -> 0); for very small V prefer
``method='Radau'`` in :func:`reduced_model.simulate.simulate`, which uses scipy's implicit
solver with the exact Jacobian.
"""

from __future__ import annotations

import numba
import numpy as np

from .equations import rhs_kernel

__all__ = ["dopri5", "STATUS_MESSAGES"]

# Butcher tableau of Dormand & Prince (1980), order 5 with embedded order 4.
_C2, _C3, _C4, _C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
_A21 = 1.0 / 5.0
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63, _A64, _A65 = (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
                                -5103.0 / 18656.0)
_B1, _B3, _B4, _B5, _B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
# error coefficients: b(5th) - b(4th)
_E1, _E3, _E4, _E5, _E6, _E7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0,
                                -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0)
# continuous extension (Shampine 1986), polynomial in s = (t - t_n) / h, columns s, s^2, s^3, s^4
_P = np.array([
    [1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0,
     -12715105075.0 / 11282082432.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0,
     87487479700.0 / 32700410799.0],
    [0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0,
     -10690763975.0 / 1880347072.0],
    [0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0,
     701980252875.0 / 199316789632.0],
    [0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0, -1453857185.0 / 822651844.0],
    [0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0],
])

STATUS_MESSAGES = {
    0: "success",
    1: "the maximum number of steps was reached; increase max_steps or shorten the run",
    2: "the step size fell below the minimum; the problem may be stiff here (small V?) - "
       "try method='Radau'",
    3: "the state became non-finite (NaN or inf); check the parameters and initial state",
}


@numba.njit(cache=True)
def dopri5(k: np.ndarray, x0: np.ndarray, t0: float, t1: float, t_out: np.ndarray,
           y_out: np.ndarray, rtol: float, atol: float, h0: float, max_steps: int,
           h_max: float) -> tuple:  # pragma: no cover - compiled
    """Integrate the reduced model from (t0, x0) to t1 with output at times ``t_out``.

    Parameters
    ----------
    k : ndarray
        Kernel parameter vector (see :mod:`reduced_model.kernel_layout`).
    x0 : ndarray (7,)
        Initial state.
    t0, t1 : float
        Start and end time [s], t1 > t0.
    t_out : ndarray (M,)
        Increasing output times in [t0, t1].
    y_out : ndarray (M, 7)
        Filled with the states at ``t_out``.
    rtol, atol : float
        Relative and absolute tolerances (mixed error norm, RMS over the components).
    h0 : float
        Initial step [s] (<= 0: automatic).
    max_steps : int
        Step budget (accepted plus rejected).
    h_max : float
        Largest step [s].

    Returns
    -------
    tuple
        ``(status, x_end, t_end, n_fev, n_accepted, n_rejected, h_last, n_out_written)``;
        status 0 is success, see :data:`STATUS_MESSAGES`.
    """
    n = x0.shape[0]
    x = x0.copy()
    t = t0
    K = np.empty((7, n))
    xs = np.empty(n)
    x_new = np.empty(n)
    rhs_kernel(x, k, K[0])
    n_fev = 1
    m = t_out.shape[0]
    j = 0
    while j < m and t_out[j] <= t0:
        y_out[j, :] = x
        j += 1
    span = t1 - t0
    if h0 <= 0.0:
        d0 = 0.0
        d1 = 0.0
        for i in range(n):
            sc = atol + rtol * abs(x[i])
            d0 += (x[i] / sc) ** 2
            d1 += (K[0, i] / sc) ** 2
        d0 = np.sqrt(d0 / n)
        d1 = np.sqrt(d1 / n)
        h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        h = min(h, 1e-3, span)
    else:
        h = min(h0, span)
    h = min(h, h_max)
    h_min = 1e-14 * max(1.0, abs(t1))
    n_acc = 0
    n_rej = 0
    status = 0
    while t < t1:
        if n_acc + n_rej >= max_steps:
            status = 1
            break
        if t + h > t1:
            h = t1 - t
        # stages
        for i in range(n):
            xs[i] = x[i] + h * _A21 * K[0, i]
        rhs_kernel(xs, k, K[1])
        for i in range(n):
            xs[i] = x[i] + h * (_A31 * K[0, i] + _A32 * K[1, i])
        rhs_kernel(xs, k, K[2])
        for i in range(n):
            xs[i] = x[i] + h * (_A41 * K[0, i] + _A42 * K[1, i] + _A43 * K[2, i])
        rhs_kernel(xs, k, K[3])
        for i in range(n):
            xs[i] = x[i] + h * (_A51 * K[0, i] + _A52 * K[1, i] + _A53 * K[2, i]
                                + _A54 * K[3, i])
        rhs_kernel(xs, k, K[4])
        for i in range(n):
            xs[i] = x[i] + h * (_A61 * K[0, i] + _A62 * K[1, i] + _A63 * K[2, i]
                                + _A64 * K[3, i] + _A65 * K[4, i])
        rhs_kernel(xs, k, K[5])
        for i in range(n):
            x_new[i] = x[i] + h * (_B1 * K[0, i] + _B3 * K[2, i] + _B4 * K[3, i]
                                   + _B5 * K[4, i] + _B6 * K[5, i])
        rhs_kernel(x_new, k, K[6])
        n_fev += 6
        err = 0.0
        finite = True
        for i in range(n):
            if not np.isfinite(x_new[i]):
                finite = False
            e = h * (_E1 * K[0, i] + _E3 * K[2, i] + _E4 * K[3, i] + _E5 * K[4, i]
                     + _E6 * K[5, i] + _E7 * K[6, i])
            sc = atol + rtol * max(abs(x[i]), abs(x_new[i]))
            err += (e / sc) ** 2
        err = np.sqrt(err / n)
        if not finite:
            if h <= h_min:
                status = 3
                break
            h *= 0.25
            n_rej += 1
            continue
        if err <= 1.0:
            # dense output for requested times in (t, t + h]
            t_next = t + h
            while j < m and t_out[j] <= t_next:
                s = (t_out[j] - t) / h
                s2 = s * s
                s3 = s2 * s
                s4 = s3 * s
                for i in range(n):
                    acc = 0.0
                    for st in range(7):
                        q = (_P[st, 0] * s + _P[st, 1] * s2 + _P[st, 2] * s3 + _P[st, 3] * s4)
                        acc += q * K[st, i]
                    y_out[j, i] = x[i] + h * acc
                j += 1
            t = t_next
            for i in range(n):
                x[i] = x_new[i]
                K[0, i] = K[6, i]
            n_acc += 1
            fac = 0.9 * err ** (-0.2) if err > 1e-10 else 5.0
            h = h * min(5.0, max(0.2, fac))
        else:
            n_rej += 1
            h = h * max(0.2, 0.9 * err ** (-0.2))
        h = min(h, h_max)
        if h < h_min:
            status = 2
            break
    return status, x, t, n_fev, n_acc, n_rej, h, j
