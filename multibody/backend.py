"""The command-line back-end of the multibody model (``--model multibody``).

:class:`MultibodyBackend` offers the same calls as ``mlg_shimmy.backends.ReducedBackend``:
``linear`` (straight rolling and eigenvalues, JSON with the reduced model's keys),
``simulate`` (a :class:`reduced_model.SimulationResult`), ``hopf`` (a
:class:`reduced_model.bifurcation.HopfScan` of the engine's HopfPoint), ``branch`` (all
periodic-orbit branches in V, a :class:`reduced_model.bifurcation.BifurcationDiagram`),
``hopf_curves`` and ``diagram`` (Hopf curves in (V, Fz)). Built Exudyn systems are cached per
geometry (:data:`multibody.build.GEOMETRIC_FIELDS`), so a sweep over V and Fz, or over
stiffness, damping and tyre constants, reuses one system; :meth:`MultibodyBackend.problem`
shares that cache with the continuation problem.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from continuation import HopfCurve, Window
from continuation.settings import worst_status
from gear.parameters import V_MIN_DEFAULT, Parameters, validate_operating_point
from reduced_model.bifurcation import BifurcationDiagram, HopfScan
from reduced_model.errors import ParameterError
from reduced_model.timeseries import Impulse, SimulationResult

if TYPE_CHECKING:
    from reduced_model.diagram2d import Diagram2D

from .build import GearModel, geometry_key
from .linear import MultibodyLinearAnalysis, linear_analysis
from .masses import MASS_CONFIGURATIONS
from .problem import JACOBIAN_METHODS, MultibodyProblem
from .simulate import simulate

__all__ = ["MultibodyBackend"]


class MultibodyBackend:
    """Exudyn rigid-body model of the gear, for the CLI and for comparisons.

    Parameters
    ----------
    mass : str
        'matched' (inertias of Table 1) or 'physical' (component masses).
    gyroscopic : bool
        Wheels spinning at V / r (True) or not (False, the paper's assumption).
    aligning : str
        Where the tyre's aligning moment acts: 'torsional' (paper) or 'assembly'.
    jacobian : str
        How the continuation problems take Jacobians: 'tree' (default) or 'exudyn'
        (:data:`multibody.problem.JACOBIAN_METHODS`).
    """

    name = "multibody"

    def __init__(self, mass: str = "matched", gyroscopic: bool = False,
                 aligning: str = "torsional", jacobian: str = "tree") -> None:
        if jacobian not in JACOBIAN_METHODS:
            raise ParameterError(f"jacobian = {jacobian!r}: choose one of {JACOBIAN_METHODS}")
        if mass not in MASS_CONFIGURATIONS:
            raise ParameterError(f"mass = {mass!r}: choose one of {MASS_CONFIGURATIONS}")
        if not isinstance(gyroscopic, bool):
            raise ParameterError(f"gyroscopic = {gyroscopic!r} must be True or False")
        self.mass = mass
        self.gyroscopic = gyroscopic
        self.aligning = aligning
        self.jacobian = jacobian
        self._models: dict[tuple[float, ...], GearModel] = {}

    def model(self, params: Parameters) -> GearModel:
        """The built Exudyn model for this geometry (built on first use, then reused with the
        non-geometric parameters updated)."""
        if not isinstance(params, Parameters):
            raise ParameterError(f"params must be a Parameters object, not {type(params)!r}")
        key = geometry_key(params)
        m = self._models.get(key)
        if m is None:
            m = GearModel(params, mass=self.mass, gyroscopic=self.gyroscopic,
                          aligning=self.aligning)
            self._models[key] = m
        else:
            m.set_parameters(params)
        return m

    def linear(self, params: Parameters, V: float, Fz: float) -> MultibodyLinearAnalysis:
        """Straight rolling at (V [m/s], Fz [N]) and its eigenvalues."""
        V, Fz = validate_operating_point(V, Fz)
        return linear_analysis(self.model(params), V, Fz)

    def simulate(self, params: Parameters, V: float, Fz: float, t_end: float,
                 init: Mapping[str, float] | None = None, impulses: Sequence[Impulse] = (),
                 progress: bool = False, **options: Any) -> SimulationResult:
        """Time simulation from straight rolling plus ``init`` (None: psi + 1 deg)."""
        V, Fz = validate_operating_point(V, Fz)
        return simulate(self.model(params), V, Fz, t_end, init=init, impulses=impulses,
                        progress=progress, **options)

    def problem(self, params: Parameters) -> MultibodyProblem:
        """The continuation problem of this configuration at ``params`` (sharing the built
        systems with :meth:`model`)."""
        if not isinstance(params, Parameters):
            raise ParameterError(f"params must be a Parameters object, not {type(params)!r}")
        return MultibodyProblem(params, mass=self.mass, gyroscopic=self.gyroscopic,
                                aligning=self.aligning, models=self._models,
                                jacobian=self.jacobian)

    def hopf(self, params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
             v_max: float = 350.0, progress: bool = False) -> HopfScan:
        """Straight rolling in V at fixed Fz [N] over [v_min, v_max] [m/s] and its Hopf
        points: a :class:`reduced_model.bifurcation.HopfScan` whose ``hopf`` are the engine's
        :class:`~continuation.HopfPoint` (V in ``param``, ``freq_hz``,
        ``lyapunov``, ``dominant_dof``, ``mode_family``), in order of V."""
        from .bifurcation import hopf_points

        return hopf_points(self.problem(params), Fz, v_min, v_max, progress=progress)

    def branch(self, params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
               v_max: float = 350.0, *, ntst: int = 40, ncol: int = 4, isolas: bool = True,
               max_steps: int = 800, progress: bool = False) -> BifurcationDiagram:
        """All periodic-orbit branches in V at Fz [N] (from every Hopf point and, with
        ``isolas``, from orbits found by multibody simulation)."""
        from .bifurcation import bifurcation_diagram

        return bifurcation_diagram(self.problem(params), Fz, v_min, v_max, ntst=ntst,
                                   ncol=ncol, isolas=isolas, max_steps=max_steps,
                                   progress=progress)

    def hopf_curves(self, params: Parameters, window: Window, fz_seeds: Sequence[float],
                    progress: bool = False) -> tuple[HopfCurve, ...]:
        """The Hopf curves in (V, Fz) inside ``window`` through the Hopf points of the slices
        Fz in ``fz_seeds`` [N]."""
        from .bifurcation import hopf_curves, hopf_points

        prob = self.problem(params)
        seeds = [h for fz in fz_seeds for h in hopf_points(prob, fz, window.a_min,
                                                           window.a_max).hopf]
        return hopf_curves(prob, seeds, window, progress=progress)

    def diagram(self, params: Parameters, *, v_min: float = V_MIN_DEFAULT,
                v_max: float = 350.0, fz_min: float = 0.0, fz_max: float = 1e6,
                n_slices: int = 8, ntst: int = 20, workers: int = 1,
                progress: bool = False) -> Diagram2D:
        """The Hopf curves of the (V, Fz) diagram (Fig. 11) with their codimension-two points,
        seeded by the Hopf points of ``n_slices`` Fz slices (``ntst`` and ``workers`` are
        accepted for the CLI and unused). Curves of periodic orbits (folds, torus points) and
        the regions are not computed for the multibody model: each of its cycle branches
        takes 20-60 s, a full diagram hours (docs/multibody.md)."""
        import time

        from reduced_model.diagram2d import Diagram2D

        from .bifurcation import codim2_points

        t0 = time.perf_counter()
        window = Window(v_min, v_max, fz_min, fz_max)
        dz = (fz_max - fz_min) / n_slices
        curves = self.hopf_curves(params, window, [fz_min + (k + 0.5) * dz
                                                   for k in range(n_slices)], progress)
        status = worst_status([c.status for c in curves])
        return Diagram2D(params=params, window=window, hopf_curves=curves, lpc_curves=(),
                         tr_curves=(), codim2=codim2_points(curves, window),
                         slices=(), boundary=(),
                         notes=(f"{self.name} model ({self.mass} masses, gyroscopic "
                                f"{self.gyroscopic}): Hopf curves only",),
                         timings={"total": time.perf_counter() - t0}, status=status,
                         message="" if status == "completed" else "a Hopf curve stopped early")
