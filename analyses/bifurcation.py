"""One-parameter bifurcation analysis of the gear in the forward velocity V (Figs. 9 and 13).

* :func:`hopf_points` - straight rolling continued in V, every Hopf point located, with its
  frequency, first Lyapunov coefficient, the DoF that dominates its critical eigenvector and
  the mode family it descends from.
* :func:`bifurcation_diagram` - all branches of periodic orbits in V: one from every Hopf point
  (a branch that ends at another Hopf point is not started again from there), plus isolas found
  by time simulation from a set of initial conditions at a grid of V values and continued from
  the simulated orbit (the psi-shimmy loop of Fig. 13 is reached no other way). The steps are
  those of :func:`analyses.discovery.periodic_branches`.

Both return results with a ``status`` (:class:`~continuation.Status`): only a
``completed`` result may feed a verdict.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from continuation import (
    CycleBranch,
    EquilibriumBranch,
    HopfPoint,
    Status,
    continuation,
)
from continuation.branch import stacked_columns, to_frame, write_csv
from continuation.checks import as_real
from continuation.settings import worst_status
from gear.model import GearProblem, Model
from gear.observables import table_units
from gear.parameters import V_MIN_DEFAULT, Parameters
from reduced_model.errors import ParameterError
from reduced_model.io import Saved, to_jsonable
from reduced_model.model import ISOLA_MAX_T_END, ReducedModel
from reduced_model.problem import MLGProblem

from .discovery import OpenEnd, OrbitSearch, UnresolvedProbe, periodic_branches
from .steps import CYCLES, HOPF_SCAN, window_settings

__all__ = ["HopfScan", "BifurcationDiagram", "hopf_points", "bifurcation_diagram",
           "DEFAULT_ISOLA_STARTS", "hopf_record", "RollingInterval", "rolling_stability",
           "ISOLA_MAX_T_END"]

#: Initial offsets (from straight rolling) tried by the isola search: large torsion, large and
#: moderate in-plane, and out-of-plane starts (deg).
DEFAULT_ISOLA_STARTS: tuple[dict[str, float], ...] = (
    {"psi": 10.0}, {"psi": 2.0}, {"delta": 3.0}, {"delta": 1.0}, {"beta": 1.0})


def hopf_record(h: HopfPoint) -> dict:
    """The CLI record of a Hopf point in V: ``{"v" [m/s], "freq_hz", "lyapunov",
    "dominant_dof", "mode_family", "criticality"}`` (and ``"kind"``, the old name of
    ``criticality``, for one release)."""
    return {"v": h.param, "freq_hz": h.freq_hz, "lyapunov": h.lyapunov,
            "dominant_dof": h.dominant_dof, "mode_family": h.mode_family,
            "criticality": h.criticality, "kind": h.criticality}


@dataclass(frozen=True)
class HopfScan(Saved):
    """Straight rolling in V and its Hopf points.

    Attributes
    ----------
    params : Parameters
        Parameter set.
    Fz : float
        Vertical force [N].
    equilibria : EquilibriumBranch
        Straight rolling in V.
    hopf : tuple of HopfPoint
        Its Hopf points, in order of V (``param`` is V [m/s]).
    """

    params: Parameters
    Fz: float
    equilibria: EquilibriumBranch
    hopf: tuple[HopfPoint, ...]

    def rolling(self) -> list["RollingInterval"]:
        """The stability of straight rolling over the V reached (:func:`rolling_stability`)."""
        return rolling_stability(self.equilibria)

    def rolling_json(self) -> dict:
        """``{"v_min", "v_max" (the V reached), "intervals": [...]}`` of :meth:`rolling`."""
        par = self.equilibria.param
        return {"v_min": float(np.min(par)), "v_max": float(np.max(par)),
                "intervals": [iv.to_dict() for iv in self.rolling()]}

    def rolling_lines(self) -> list[str]:
        """The stability of straight rolling, one line per interval."""
        return [iv.describe() for iv in self.rolling()]

    def to_json(self) -> dict:
        """The CLI's JSON: status, message, the Hopf points and straight rolling's
        stability."""
        return {"mu": self.params.mu, "Fz": self.Fz, "status": str(self.status),
                "message": self.message, "hopf": self.summary(),
                "straight_rolling": self.rolling_json()}

    @property
    def status(self) -> Status:
        """The status of the continuation of straight rolling."""
        return self.equilibria.status

    @property
    def message(self) -> str:
        """How the continuation of straight rolling ended."""
        return self.equilibria.message

    def summary(self) -> list[dict]:
        """One :func:`hopf_record` per Hopf point."""
        return [hopf_record(h) for h in self.hopf]

    def check_loaded(self) -> None:
        """Consistency of a loaded scan (raises ValueError naming the fault)."""
        if not isinstance(self.params, Parameters):
            raise ValueError(f"params = {self.params!r:.60} is not a Parameters")
        self.equilibria.check_loaded()
        if not all(isinstance(h, HopfPoint) for h in self.hopf):
            raise ValueError("hopf must hold HopfPoint records")

    def table(self) -> dict[str, np.ndarray]:
        """Straight rolling along V: V, the observables (psi [deg], delta~, beta~, lambda
        [mm]), the number of unstable eigenvalues, the largest real part [1/s] and the special
        points' labels (H, EP) at their nearest rows."""
        eq = self.equilibria
        prob = eq.problem if eq.problem is not None else MLGProblem(self.params, Fz=self.Fz)
        p = np.array(eq.p, float)
        obs = prob.observables(np.asarray(eq.x), p)
        base = eq.table()
        cols: dict[str, np.ndarray] = {eq.param_name: np.asarray(eq.param)}
        cols.update({k: np.asarray(v) for k, v in obs.items()})
        cols["n_unstable"] = np.asarray(eq.n_unstable)
        cols["max_re_eigenvalue"] = base["max_re_eigenvalue"]
        cols["special"] = base["special"]
        return cols

    def to_csv(self, path: str) -> None:
        """Write :meth:`table` as CSV, atomically (units in the header)."""
        table = self.table()
        write_csv(table, path, table_units(table, max_re_eigenvalue="1/s"))


@dataclass(frozen=True)
class RollingInterval:
    """An interval of V over which straight rolling has the same number of unstable
    eigenvalues.

    Attributes
    ----------
    v_start, v_end : float
        The interval [m/s]; its ends are located special points (H, BP, LP) where the count
        changes at one, else midway between the two computed points, or the ends of the V
        reached.
    n_unstable : int
        Eigenvalues with positive real part (0: stable).
    v_modes : float
        The V of the computed point where ``modes`` were read [m/s] (the middle one of the
        interval).
    modes : tuple of str
        The unstable modes at ``v_modes``, e.g. ``"oscillatory 36.4 Hz
        (psi)"`` or ``"real +161 1/s (psi)"`` (dominant DoF by energy share; '' where the
        problem gives none).
    """

    v_start: float
    v_end: float
    n_unstable: int
    modes: tuple[str, ...] = ()
    v_modes: float = float("nan")

    @property
    def stable(self) -> bool:
        """No unstable eigenvalue."""
        return self.n_unstable == 0

    def describe(self) -> str:
        """``'stable for V in (a, b) m/s'`` or ``'unstable for V in (a, b) m/s: modes'``."""
        where = f"V in ({self.v_start:.4f}, {self.v_end:.4f}) m/s"
        if self.stable:
            return f"stable for {where}"
        n = f"{self.n_unstable} unstable eigenvalue(s)"
        if not self.modes:
            return f"unstable for {where}: {n}"
        return f"unstable for {where}: {n}, at V = {self.v_modes:.4g} m/s " + "; ".join(
            self.modes)

    def to_dict(self) -> dict:
        """JSON-ready: ``{"v_start", "v_end", "stable", "n_unstable", "modes", "v_modes"}``."""
        return {"v_start": self.v_start, "v_end": self.v_end, "stable": self.stable,
                "n_unstable": self.n_unstable, "modes": list(self.modes),
                "v_modes": None if np.isnan(self.v_modes) else self.v_modes}


def _modes_at(eq: EquilibriumBranch, k: int) -> tuple[str, ...]:
    """The unstable modes of straight rolling at point k of ``eq`` (one per conjugate
    pair)."""
    prob = eq.problem
    lam = eq.eigenvalues[k]
    unstable = [z for z in lam if z.real > 0 and z.imag >= 0]
    if prob is None:
        return tuple(_mode_text(z, "") for z in unstable)
    q = np.array(eq.p, dtype=float)
    q[prob.index(eq.param_name)] = eq.param[k]
    x = np.asarray(eq.x[k], float)
    w, vecs = np.linalg.eig(prob.fx(x[None, :], q)[0])
    out = []
    for z in unstable:
        j = int(np.argmin(np.abs(w - z)))
        try:
            dof = prob.classify_mode(complex(w[j]), vecs[:, j], x, q)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            dof = ""
        out.append(_mode_text(z, dof))
    return tuple(out)


def _mode_text(z: complex, dof: str) -> str:
    tail = f" ({dof})" if dof else ""
    if abs(z.imag) > 1e-9 * max(1.0, abs(z)):
        return f"oscillatory {z.imag / (2 * np.pi):.4g} Hz, growth {z.real:.3g} 1/s{tail}"
    return f"real {z.real:+.4g} 1/s{tail}"


def rolling_stability(eq: EquilibriumBranch) -> list[RollingInterval]:
    """The stability of straight rolling along ``eq`` (a branch in V): the intervals of
    constant unstable count, with the unstable modes of each.

    The ends of an interval are the special point between the two points where the count
    changes (H, BP or LP, located), else their midpoint.
    """
    par = np.asarray(eq.param, float)
    nu = np.asarray(eq.n_unstable, int)
    if par.size == 0:
        return []
    sp = {}
    for s in eq.special_points:
        if s.type in ("H", "BP", "LP"):
            sp.setdefault(int(s.index), float(s.param))
    runs = []
    i = 0
    while i < par.size:
        j = i
        while j + 1 < par.size and nu[j + 1] == nu[i]:
            j += 1
        runs.append((i, j))
        i = j + 1
    ends = []
    for (i, j), (i2, _) in zip(runs, runs[1:]):
        cut = next((sp[k] for k in (j, i2) if k in sp), 0.5 * (par[j] + par[i2]))
        ends.append(cut)
    out = []
    for r, (i, j) in enumerate(runs):
        a = float(par[i]) if r == 0 else ends[r - 1]
        b = float(par[j]) if r == len(runs) - 1 else ends[r]
        lo, hi = min(a, b), max(a, b)
        k = (i + j) // 2
        modes = _modes_at(eq, k) if nu[i] > 0 else ()
        out.append(RollingInterval(v_start=lo, v_end=hi, n_unstable=int(nu[i]), modes=modes,
                                   v_modes=float(par[k]) if nu[i] > 0 else float("nan")))
    return sorted(out, key=lambda iv: iv.v_start)


def _check_window(v_min: float, v_max: float) -> tuple[float, float]:
    v_min = as_real(v_min, "v_min", "(0, inf) m/s")
    v_max = as_real(v_max, "v_max", "(0, inf) m/s")
    if not 0 < v_min < v_max:
        raise ParameterError(f"V window [{v_min!r}, {v_max!r}] m/s must satisfy "
                             "0 < v_min < v_max")
    return v_min, v_max


def hopf_points(params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
                v_max: float = 350.0, *, progress: bool = False,
                problem: GearProblem | None = None, labels: bool = True,
                model: Model | None = None) -> HopfScan:
    """Continue straight rolling in V over [v_min, v_max] [m/s] at vertical force Fz [N] and
    locate its Hopf points.

    Parameters
    ----------
    params : Parameters
        Geometry and Table 1 values.
    Fz : float
        Vertical force [N].
    v_min, v_max : float
        Velocity window [m/s].
    progress : bool
        Show a progress bar.
    problem : GearProblem, optional
        The continuation problem (default: ``model.problem(params)``).
    labels : bool
        Give the Hopf points their dominant DoF and mode family (the family follows the mode
        to Fz = 0: about 30 ms a point).
    model : Model, optional
        The model (:class:`gear.model.Model`; default: the reduced model).

    Raises
    ------
    ParameterError
        For an invalid window or Fz.
    """
    v_min, v_max = _check_window(v_min, v_max)
    Fz = as_real(Fz, "Fz", "[0, inf) N")
    if Fz < 0:
        raise ParameterError(f"Fz = {Fz!r} N is outside the allowed range [0, inf) N")
    prob = problem if problem is not None else (model or ReducedModel()).problem(params)
    p = prob.with_values(V=v_min, Fz=Fz)
    settings = window_settings(HOPF_SCAN, v_min, v_max)
    # the reduced model's straight rolling is found from x = 0 by the first correction
    x0 = np.zeros(prob.n) if type(prob) is MLGProblem else prob.straight_rolling(p)
    eq = continuation(prob, x0, p, "V", settings=settings, progress=progress, labels=labels)
    return HopfScan(params=prob.params, Fz=float(Fz), equilibria=eq,
                    hopf=tuple(eq.points("H")))


@dataclass(frozen=True)
class BifurcationDiagram(Saved):
    """All branches in V at one (mu, Fz): straight rolling and periodic orbits.

    Attributes
    ----------
    params : Parameters
        Parameter set.
    Fz : float
        Vertical force [N].
    v_min, v_max : float
        Window [m/s].
    hopf : HopfScan
        Straight rolling and its Hopf points.
    branches : tuple of CycleBranch
        Periodic-orbit branches (from Hopf points, then isolas).
    origins : tuple of str
        How each branch was started ('hopf V=...' or 'simulation V=... init=...').
    notes : tuple of str
        Failures and skipped starts, for the record.
    status : Status
        ``completed`` when straight rolling and every branch ran to its end; otherwise the
        worst of their statuses (``interrupted`` if the user stopped the run).
    message : str
        What stopped early, if anything.
    unresolved : tuple of UnresolvedProbe
        Orbits found by the isola search that are on no branch found and could not be
        continued (or whose branch did not run to its end); they do not change ``status``,
        which covers straight rolling and the branches from Hopf points.
    open_ends : tuple of OpenEnd
        Branches from Hopf points whose corrector failed inside the window (also on a finer
        mesh with a smaller step) after at least two orbits: they keep their points and
        special points, and the diagram keeps ``status`` completed, but what lies beyond each
        open end is not known (listed by :meth:`unresolved_lines`).
    """

    params: Parameters
    Fz: float
    v_min: float
    v_max: float
    hopf: HopfScan
    branches: tuple[CycleBranch, ...]
    origins: tuple[str, ...]
    notes: tuple[str, ...] = field(default=())
    status: Status = Status.COMPLETED
    message: str = ""
    unresolved: tuple[UnresolvedProbe, ...] = field(default=())
    open_ends: tuple[OpenEnd, ...] = field(default=())

    def unresolved_lines(self) -> list[str]:
        """What the diagram leaves open, one sentence per unresolved probe, then one per open
        end of a branch."""
        def v(x: float) -> str:
            return f"V = {x:.4g} m/s"

        return ([u.describe(v) for u in self.unresolved] +
                [e.describe(v) for e in self.open_ends])

    def summary(self) -> list[dict]:
        """The CLI's JSON: one object per branch (special points, stable intervals)."""
        out = []
        for br, origin in zip(self.branches, self.origins):
            d = br.summary()
            d["origin"] = origin
            d["special_points"] = [{"type": s["type"], "v": s["param"], "period": s["period"],
                                    "dominant_dof": s.get("dominant_dof", "")}
                                   for s in d["special_points"] if s["type"] != "EP"]
            out.append(d)
        return out

    def stable_intervals(self) -> list[tuple[float, float, str]]:
        """Stable intervals of all branches, sorted."""
        return sorted(iv for br in self.branches for iv in br.stable_intervals())

    def check_loaded(self) -> None:
        """Consistency of a loaded diagram (raises ValueError naming the fault)."""
        self.hopf.check_loaded()
        if len(self.origins) != len(self.branches):
            raise ValueError(f"{len(self.branches)} branches but {len(self.origins)} origins")
        for k, br in enumerate(self.branches):
            try:
                br.check_loaded()
            except ValueError as exc:
                raise ValueError(f"branch {k}: {exc}") from None

    def table(self) -> dict[str, np.ndarray]:
        """All branches one under the other (columns of :meth:`CycleBranch.table` plus
        ``branch`` (index) and ``origin``)."""
        return stacked_columns([({"branch": k, "origin": o}, br)
                                for k, (br, o) in enumerate(zip(self.branches, self.origins))])

    def to_dataframe(self):
        """:meth:`table` as a pandas DataFrame (pandas is optional)."""
        table = self.table()
        return to_frame(table, table_units(table))

    def to_csv(self, path: str) -> None:
        """Write :meth:`table` as CSV, atomically."""
        table = self.table()
        write_csv(table, path, table_units(table))

    def to_json(self) -> dict:
        """Summary plus Hopf points, JSON-ready."""
        return {"mu": self.params.mu, "Fz": self.Fz, "status": str(self.status),
                "message": self.message, "hopf": self.hopf.summary(),
                "straight_rolling": self.hopf.rolling_json(),
                "branches": to_jsonable(self.summary()),
                "unresolved": [dict(to_jsonable(u), text=t, shimmy_type=u.dominant_dof)  # old key
                               for u, t in
                               zip(self.unresolved, self.unresolved_lines())],
                "open_ends": [dict(to_jsonable(e), text=t) for e, t in
                              zip(self.open_ends,
                                  self.unresolved_lines()[len(self.unresolved):])],
                "notes": list(self.notes)}


def bifurcation_diagram(params: Parameters, Fz: float, v_min: float = V_MIN_DEFAULT,
                        v_max: float = 350.0, *, ntst: int = 40, ncol: int = 4,
                        isolas: bool = True, isola_v: Sequence[float] | None = None,
                        isola_starts: Sequence[dict[str, float]] = DEFAULT_ISOLA_STARTS,
                        max_steps: int = 800, v_scan_max: float | None = None,
                        ds_max: float | None = None, progress: bool = False,
                        problem: GearProblem | None = None,
                        simulate_at=None, isola_t_end: float | None = None,
                        extend_at=None, isola_max_t_end: float | None = None,
                        labels: bool = True, model: Model | None = None,
                        open_ends: bool = True) -> BifurcationDiagram:
    """All periodic-orbit branches in V over [v_min, v_max] at Fz [N].

    Parameters
    ----------
    params : Parameters
        Geometry and Table 1 values.
    Fz : float
        Vertical force [N].
    v_min, v_max : float
        Velocity window [m/s] (v_min > 0; default 0.05 to 350).
    ntst, ncol : int
        Collocation mesh.
    isolas : bool
        Search for branches not connected to a Hopf point by simulation.
    isola_v : sequence of float, optional
        Velocities of the isola search [m/s] (default: 12 values spread over the window).
    isola_starts : sequence of dict
        Initial offsets of the isola search (see :data:`DEFAULT_ISOLA_STARTS`).
    max_steps : int
        Step limit per branch.
    v_scan_max : float, optional
        Also look for Hopf points in (v_max, v_scan_max] [m/s] and continue their branches
        over [v_min, v_scan_max]: branches born beyond the window that come into it (the
        delta-shimmy of high loads). Hopf points and branch parts beyond v_max are kept.
    ds_max : float, optional
        Largest continuation step in V [m/s] (default: 3, at most a 20th of the window).
    progress : bool
        Show progress bars.
    problem : GearProblem, optional
        The continuation problem (default: ``model.problem(params)``).
    simulate_at : callable, optional
        ``simulate_at(V, init) -> SimulationResult`` of ``isola_t_end`` seconds at (V, Fz) for
        the isola search (default: the model's :meth:`~gear.model.Model.probe`).
    isola_t_end : float, optional
        Duration of each isola-search run [s] (default: the model's ``isola_t_end``).
    extend_at : callable, optional
        ``extend_at(V, x0, duration) -> SimulationResult``: continues an isola-search run that
        has not settled (default: the model's ``probe`` from ``x0``; with a custom
        ``simulate_at`` and none given, unsettled runs are recorded as unresolved).
    isola_max_t_end : float, optional
        Largest simulated time of one isola-search run [s] (default: the model's
        ``isola_max_t_end``).
    labels : bool
        Give the Hopf points their dominant DoF and mode family (see :func:`hopf_points`).
    model : Model, optional
        The model (:class:`gear.model.Model`; default: the reduced model): its problem and,
        for the isola search, its simulation.
    open_ends : bool
        A branch from a Hopf point whose corrector fails inside the window (after a retry on
        a mesh twice as fine with the same largest step) ends there with its points, recorded
        in ``open_ends``; the diagram stays ``completed`` (False: it is ``failed``).
    """
    model = model or ReducedModel()
    isola_t_end = model.isola_t_end if isola_t_end is None else isola_t_end
    isola_max_t_end = model.isola_max_t_end if isola_max_t_end is None else isola_max_t_end

    v_scan = max(v_max, v_scan_max or v_max)
    prob = problem if problem is not None else model.problem(params)
    scan = hopf_points(params, Fz, v_min, v_scan, progress=progress, problem=prob,
                       labels=labels)
    span = v_max - v_min
    settings = window_settings(CYCLES, v_min, v_max, max_steps=max_steps, ntst=ntst, ncol=ncol,
                               **({"ds_max": ds_max} if ds_max else {}))
    settings_ext = dataclasses.replace(settings, p_max=v_scan)
    search = None
    if isolas:
        vs = (np.asarray(isola_v, float) if isola_v is not None
              else np.linspace(v_min + 0.04 * span, v_max - 0.04 * span, 12))
        if simulate_at is None:
            def simulate_at(V: float, init: dict):
                return model.probe(prob.params, V, Fz, isola_t_end, init=init)

            def extend_at(V: float, x0: np.ndarray, duration: float):
                return model.probe(prob.params, V, Fz, duration, x0=x0)
        search = OrbitSearch(values=[float(v) for v in vs], starts=tuple(isola_starts),
                             simulate_at=simulate_at, t_end=isola_t_end, extend_at=extend_at,
                             max_t_end=max(isola_max_t_end, isola_t_end))
    if scan.status is Status.INTERRUPTED:
        return BifurcationDiagram(params=prob.params, Fz=float(Fz), v_min=float(v_min),
                                  v_max=float(v_max), hopf=scan, branches=(), origins=(),
                                  status=Status.INTERRUPTED, message=scan.message)
    found = periodic_branches(
        scan.hopf, settings=settings,
        settings_for=lambda h: settings if h.param <= v_max else settings_ext,
        search=search, problem=prob, p=prob.with_values(V=v_min, Fz=Fz), param="V",
        describe=lambda v: f"V={v:.6g}", progress=progress, open_ends=open_ends)
    status = worst_status([scan.status, found.status])
    message = found.message if found.status is not Status.COMPLETED else (
        scan.message if scan.status is not Status.COMPLETED else "")
    return BifurcationDiagram(params=prob.params, Fz=float(Fz), v_min=float(v_min),
                              v_max=float(v_max), hopf=scan, branches=found.branches,
                              origins=found.origins, notes=found.notes, status=status,
                              message=message, unresolved=found.unresolved,
                              open_ends=found.open_ends)
