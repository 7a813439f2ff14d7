"""Mass configurations of the multibody gear: ``matched`` and ``physical``.

The kinematic tree has five links (see :mod:`multibody.build`):

0. upper strut (main fitting and side-stay), turning about the side-stay hinge u_beta;
1. lower strut (outer cylinder below the in-plane pivot), turning about u_delta;
2. wheel assembly (sliding tube, torque links, axle, brake housings), turning about the strut
   axis u_psi (relative twist psi_s);
3. left wheel and 4. right wheel (rim, tyre and brake rotors), spinning about the axle.

Each link's mass properties are given in its own joint frame (local z = the hinge axis; link 2
uses the strut frame, x forward, y along the axle, z up the strut).

``matched``
    Reproduces the reduced model's inertia matrix diag(I_psi, I_delta, I_beta cos^2 p) in the
    coordinates (psi, delta, beta) at the undeflected state *exactly*: every link is massless
    and carries a rotational inertia only about its own hinge (rank-one inertia tensors),
    I_beta cos^2 p on link 0, I_delta on link 1, I_psi on link 2. The angular velocity of
    link 1 is beta' u_beta + delta' u_delta with u_beta perpendicular to u_delta, so its
    energy is I_delta delta'^2 / 2; the component of link 2's angular velocity along the
    strut is psi_s' + beta' (u_beta . u_psi) = psi' (the wheel twist rate), so its energy is
    I_psi psi'^2 / 2. The wheels carry only their polar inertia J_p about the axle (used
    when the gyroscopic effect is on; with free bearings a non-spinning wheel's polar inertia
    drops out of the motion of the assembly).

``physical``
    Plausible masses for the gear of Table 1 (a mid-size airliner main gear with the paper's
    28.5 in tyres), built from components with the parallel-axis theorem. The component
    values are engineering estimates, documented in docs/multibody.md with their basis. The
    resulting inertias differ from Table 1, so the frequencies and the shimmy map differ too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from continuation.errors import ParameterError

from .geometry import GearGeometry

__all__ = [
    "MASS_CONFIGURATIONS",
    "TINY_MASS",
    "WHEEL_DIAMETRAL_INERTIA",
    "WHEEL_MASS",
    "WHEEL_POLAR_INERTIA",
    "Component",
    "LinkMass",
    "MassConfiguration",
    "mass_configuration",
    "matched_configuration",
    "physical_configuration",
]

MASS_CONFIGURATIONS = ("matched", "physical")

#: Rotating mass of one wheel (tyre ~35 kg, rim ~20 kg, brake rotor share ~15 kg) [kg].
WHEEL_MASS = 70.0
#: Polar inertia of one wheel about the axle [kg m^2]: radius of gyration 0.256 m = 0.71 r
#: (tyre mass concentrated towards the tread).
WHEEL_POLAR_INERTIA = 4.6
#: Diametral inertia of one wheel about its centre [kg m^2] (~J_p / 2 plus the tyre width).
WHEEL_DIAMETRAL_INERTIA = 2.6


@dataclass(frozen=True)
class LinkMass:
    """Mass properties of one link in its joint frame.

    Attributes
    ----------
    mass : float
        [kg] (may be 0 for the massless links of the matched configuration).
    com : ndarray (3,)
        Centre of mass in the link frame [m].
    inertia : ndarray (3, 3)
        Inertia tensor about the centre of mass, link-frame axes [kg m^2]; symmetric,
        positive semi-definite.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class Component:
    """A part of a link: mass [kg], centre [m] and inertia about its centre [kg m^2], in the
    link frame."""

    name: str
    mass: float
    centre: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]


@dataclass(frozen=True)
class MassConfiguration:
    """The five links' mass properties and where they come from.

    Attributes
    ----------
    name : str
        'matched' or 'physical'.
    links : tuple of 5 LinkMass
        Upper strut, lower strut, wheel assembly, left wheel, right wheel.
    wheel_polar_inertia : float
        J_p of one wheel about the axle [kg m^2] (sets the gyroscopic moment).
    components : tuple of tuple of Component
        For 'physical': the parts of each link (empty for 'matched').
    """

    name: str
    links: tuple[LinkMass, ...]
    wheel_polar_inertia: float
    components: tuple[tuple[Component, ...], ...] = ()

    @property
    def total_mass(self) -> float:
        """Sum of the link masses [kg]."""
        return float(sum(lk.mass for lk in self.links))


#: Mass given to the "massless" links of the matched configuration [kg], placed at the joint
#: origins: Exudyn's kinematic tree needs a positive mass per link (zero gives NaN in its mass
#: matrix). Its largest effect, 1e-6 kg at 1.75 m from the beta hinge, is 3e-6 kg m^2.
TINY_MASS = 1e-12


def _rank_one(value: float) -> np.ndarray:
    return np.diag([0.0, 0.0, float(value)])


def matched_configuration(geom: GearGeometry,
                          wheel_polar_inertia: float = WHEEL_POLAR_INERTIA
                          ) -> MassConfiguration:
    """Massless links with hinge inertias I_beta cos^2 p, I_delta, I_psi (see module)."""
    prm = geom.params
    z = np.zeros(3)
    m = TINY_MASS
    links = (LinkMass(m, z.copy(), _rank_one(prm.I_beta * geom.cos2_p)),
             LinkMass(m, z.copy(), _rank_one(prm.I_delta)),
             LinkMass(m, z.copy(), _rank_one(prm.I_psi)),
             LinkMass(m, z.copy(), _rank_one(wheel_polar_inertia)),
             LinkMass(m, z.copy(), _rank_one(wheel_polar_inertia)))
    return MassConfiguration("matched", links, float(wheel_polar_inertia))


def _combine(parts: tuple[Component, ...]) -> LinkMass:
    """Mass, centre of mass and inertia about it of rigidly joined parts (parallel axes)."""
    m = sum(c.mass for c in parts)
    com = sum(c.mass * np.array(c.centre) for c in parts) / m
    J = np.zeros((3, 3))
    for c in parts:
        d = np.array(c.centre) - com
        J += np.array(c.inertia, dtype=float) + c.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return LinkMass(float(m), com, J)


def _rod(name: str, mass: float, centre: tuple[float, float, float], length: float,
         radius: float, axis: int) -> Component:
    """Thin-walled tube of given length along local axis ``axis`` (0, 1, 2)."""
    trans = mass * (length ** 2 / 12.0 + radius ** 2 / 2.0)
    axial = mass * radius ** 2
    diag = [trans, trans, trans]
    diag[axis] = axial
    return Component(name, mass, centre, _tensor(np.diag(diag)))


def physical_configuration(geom: GearGeometry) -> MassConfiguration:
    """Plausible component masses for the Table 1 gear (about 720 kg in all).

    The link frames: link 0's z axis is u_beta, its x axis the strut direction projected
    normal to u_beta; link 1's z axis is u_delta0, x the strut axis; link 2 is the strut frame
    (x forward, y axle, z strut); wheel frames have z along the axle.
    """
    prm = geom.params
    F0, F1 = geom.frames[0], geom.frames[1]
    L_up = prm.L_beta - prm.L_delta

    def in_frame(F: np.ndarray, origin: np.ndarray, p_global: np.ndarray) -> tuple:
        v = F.T @ (p_global - origin)
        return (float(v[0]), float(v[1]), float(v[2]))

    # upper strut: main fitting (tube along the strut from P_beta down to P_delta) plus the
    # side-stay, folded into the same link (it turns with beta about the hinge line).
    mid_upper = 0.5 * L_up * geom.u_psi0
    tube_local = in_frame(F0, geom.P_beta, mid_upper)
    upper_parts = (
        _rotated_rod("main fitting", 220.0, tube_local, L_up, 0.10, F0.T @ geom.u_psi0),
        _point("side-stay (lumped at 1/3 of the hinge line)", 60.0,
                  in_frame(F0, geom.P_beta, geom.P_beta + 0.6 * geom.u_beta
                           - 0.5 * L_up * geom.u_psi0), (5.0, 5.0, 1.0)),
    )
    lower_parts = (
        _rotated_rod("outer cylinder below the pivot", 80.0,
                     in_frame(F1, np.zeros(3), -0.2 * geom.u_psi0), 0.4, 0.10,
                     F1.T @ geom.u_psi0),
    )
    e, a, Ld = prm.e, prm.a, prm.L_delta
    wheel_parts = (
        _rod("sliding tube and piston", 70.0, (0.0, 0.0, -0.4 * Ld), 0.8, 0.08, 2),
        _rod("axle", 40.0, (-e, 0.0, -Ld), 2 * a + 0.2, 0.06, 1),
        _point("torque links", 15.0, (0.15, 0.0, -0.5 * Ld), (0.2, 0.2, 0.1)),
        _point("left brake housing and stators", 30.0, (-e, a - 0.05, -Ld), (0.6, 1.0, 0.6)),
        _point("right brake housing and stators", 30.0, (-e, -a + 0.05, -Ld),
                  (0.6, 1.0, 0.6)),
    )
    wheel = _point("wheel, tyre and brake rotors", WHEEL_MASS, (0.0, 0.0, 0.0),
                   (WHEEL_DIAMETRAL_INERTIA, WHEEL_DIAMETRAL_INERTIA, WHEEL_POLAR_INERTIA))
    parts = (upper_parts, lower_parts, wheel_parts, (wheel,), (wheel,))
    links = tuple(_combine(p) for p in parts)
    return MassConfiguration("physical", links, WHEEL_POLAR_INERTIA, parts)


def _tensor(J: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    return tuple(tuple(float(v) for v in row) for row in np.asarray(J))


def _point(name: str, mass: float, centre: tuple[float, float, float],
           diag: tuple[float, float, float]) -> Component:
    return Component(name, mass, centre, _tensor(np.diag(diag)))


def _rotated_rod(name: str, mass: float, centre: tuple[float, float, float], length: float,
                 radius: float, axis_local: np.ndarray) -> Component:
    """Thin-walled tube of given length and radius whose axis is the local vector
    ``axis_local`` (any direction: the full inertia tensor is kept)."""
    n = np.asarray(axis_local, dtype=float) / np.linalg.norm(axis_local)
    trans = mass * (length ** 2 / 12.0 + radius ** 2 / 2.0)
    axial = mass * radius ** 2
    J = trans * np.eye(3) + (axial - trans) * np.outer(n, n)
    return Component(name, mass, centre, _tensor(J))


def mass_configuration(name: str, geom: GearGeometry) -> MassConfiguration:
    """The configuration called ``name`` ('matched' or 'physical').

    Raises
    ------
    ParameterError
        For an unknown name.
    """
    if name == "matched":
        return matched_configuration(geom)
    if name == "physical":
        return physical_configuration(geom)
    raise ParameterError(f"mass = {name!r}: choose one of {MASS_CONFIGURATIONS}")
