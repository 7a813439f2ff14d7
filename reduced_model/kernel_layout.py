"""Layout of the flat parameter vector ``k`` that the compiled kernels read.

The kernels do not know about :class:`Parameters`; they read V, Fz, the tyre and structural
constants and the derived geometry (unit vectors and rake-rotated body points) from one float64
array, so changing mu, rho or the rake only changes numbers, never code.

The model-form options of :class:`Parameters` that change the equations enter the same way,
as two switch entries that are exactly 0.0 or 1.0:

``psi_s_twist``
    1.0 for ``psi_s = 'twist'`` (the wheels turn by psi + beta sin p about the strut and the
    contact-front velocities use its rate), 0.0 for ``'torsion'`` (psi and psi'). The kernels
    multiply the beta sin p terms of the rotation angle and of its rate by it.
``lagrangian``
    1.0 for ``equations = 'lagrangian'``, 0.0 for ``'paper'``. The kernels multiply the
    coupling c(delta) = u_beta . u_psi + sin p and its derivative by it, so with 0.0 every
    Lagrangian term is an exact zero and the paper's equations remain (docs/model.md,
    reading 14).

A switch multiplies exact zeros into terms, never branches, so one compiled kernel serves
every option and its exact derivatives stay exact.

The torsion link's freeplay (``Parameters.freeplay_psi``, ``freeplay_smoothing``) enters as the
last two entries ``freeplay_d`` and ``freeplay_eps`` [rad], after the geometry, so that the
generated kernels (which read the entries before them) are unchanged. The generated kernels do
not read them; :mod:`reduced_model._freeplay_kernels` does, and where both are exactly 0.0 it
calls the generated kernels unchanged (docs/freeplay.md).
"""

from __future__ import annotations

import numpy as np

from gear.geometry import Geometry
from gear.parameters import Parameters

__all__ = ["K_NAMES", "K_INDEX", "N_K", "kernel_vector", "model_form_switches", "IDX_V",
           "IDX_FZ", "IDX_MEXT", "IDX_FREEPLAY"]

_SCALARS = ["V", "Fz", "a", "r", "h", "L", "k_t", "k_alpha", "k_lambda", "c_lambda", "alpha_m",
            "I_psi", "I_delta", "I_beta", "c_psi", "c_delta", "c_beta", "k_psi", "k_delta",
            "k_beta", "sin_p", "cos_p", "M_ext_psi", "M_ext_delta", "M_ext_beta", "psi_s_twist",
            "lagrangian"]
_VECTORS = ["u_psi0", "u_beta", "u_delta0", "q_beta", "q_0", "q_L", "q_R"]
#: Read by the freeplay wrapper only (radians), after everything the generated kernels read.
_FREEPLAY = ["freeplay_d", "freeplay_eps"]

#: Names of the entries of ``k``, in order.
K_NAMES: tuple[str, ...] = tuple(_SCALARS + [f"{v}_{c}" for v in _VECTORS for c in "xyz"]
                                 + _FREEPLAY)
K_INDEX: dict[str, int] = {n: i for i, n in enumerate(K_NAMES)}
N_K = len(K_NAMES)
IDX_V = K_INDEX["V"]
IDX_FZ = K_INDEX["Fz"]
IDX_MEXT = (K_INDEX["M_ext_psi"], K_INDEX["M_ext_delta"], K_INDEX["M_ext_beta"])
#: Indices of the freeplay half-width d and smoothing eps [rad].
IDX_FREEPLAY = (K_INDEX["freeplay_d"], K_INDEX["freeplay_eps"])


def model_form_switches(params: Parameters) -> dict[str, float]:
    """The switch entries of ``k`` for the model-form options of ``params`` (0.0 or 1.0)."""
    return {"psi_s_twist": 1.0 if params.psi_s == "twist" else 0.0,
            "lagrangian": 1.0 if params.equations == "lagrangian" else 0.0}


def kernel_vector(geom: Geometry, V: float, Fz: float,
                  M_ext: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Build ``k`` for a geometry and operating point.

    Parameters
    ----------
    geom : Geometry
        Derived geometry (and its :class:`Parameters`).
    V : float
        Forward velocity [m/s].
    Fz : float
        Vertical force [N].
    M_ext : tuple of 3 floats
        External generalised moments on psi, delta, beta [N m].
    """
    prm = geom.params
    k = np.empty(N_K)
    vals = {"V": V, "Fz": Fz, "sin_p": np.sin(geom.p), "cos_p": np.cos(geom.p),
            "M_ext_psi": M_ext[0], "M_ext_delta": M_ext[1], "M_ext_beta": M_ext[2],
            **model_form_switches(prm)}
    for name in _SCALARS:
        k[K_INDEX[name]] = vals[name] if name in vals else getattr(prm, name)
    for v in _VECTORS:
        arr = getattr(geom, v)
        for i, c in enumerate("xyz"):
            k[K_INDEX[f"{v}_{c}"]] = arr[i]
    k[IDX_FREEPLAY[0]] = prm.freeplay_psi_rad
    k[IDX_FREEPLAY[1]] = prm.freeplay_smoothing_rad
    return k
