"""Stability regions of a (V, Fz) diagram as the faces of the arrangement of its curves.

Inside the window, the computed Hopf, fold-of-cycles (LPC) and torus (TR) curves cut the plane
into faces (shapely's ``polygonize`` of the union of the curves and the window's edge). On a
face the set of stable states - straight rolling and each stable shimmy type - does not
change, because every change of stability happens on one of those curves. Each face is
classified from the one-parameter slices that cross it: a slice at Fz gives, at every V, which
states are stable; the face's samples are the midpoints of its chords along the slices.
A stable orbit at a sample is named by its own dominant DoF, that of the orbits of its
stable run at the sample's V (``SliceResult.pieces``), not by the type of most of the orbits
of a stable interval: at mu = 7 deg, Fz = 4.0625e5 N the psi interval over 3.2-210.6 m/s
merges three stable runs of an S-shaped branch, and the one stable at 134.9 m/s has
beta-dominated orbits there (simulations settle on beta-shimmy of 100-105 mm).

* ``classified`` - at least :data:`AGREEMENT` of the samples agree (a single slice can miss a
  branch where its continuation failed; the majority decides, and ``agreement`` records it);
* ``unresolved`` - no such majority: a curve that bounds a region inside the face was not
  followed (it ended, or was never started); the figure says so rather than shade a guess;
* a face whose samples reach no majority only because a stable orbit changes its dominant DoF
  (a slice inside the face has a stable run turning from beta- to psi-dominated orbits with
  no special point between: ``SliceResult.morphs``; or a stable orbit at a sample lies on a
  run whose orbits turn type along it, inside the face or past its edge:
  ``SliceResult.pieces``) is classified once those types are one: its label names them
  together (``'beta/psi'``), a stable shimmy whose type changes across the face. The
  samples are then compared by how many distinct stable orbits of each such group they
  have: a majority with one orbit of the group is ``'beta/psi'``, with two ``'beta+psi'``
  (two stable shimmies, one of which turns type: mu = 24 deg, (64.6 m/s, 2.19e5 N) has a
  beta- and a psi-shimmy, (6.6 m/s, 2.81e5 N) a psi-shimmy and one whose orbits turn to
  beta-shimmy further along its run); a sample with more distinct orbits of a group than
  the majority names keeps the face unresolved (a slice may miss an orbit, it does not
  make one up);
* ``unsampled`` - no slice crosses the face (or every crossing is where an orbit's
  stability is unknown: its multipliers failed their accuracy check, so that sample is no
  evidence) (:func:`regions_from_curves` can run extra slices
  through such faces).

Samples closer to a face's boundary than :data:`EDGE_MARGIN` (window units) are not used: a
slice's interval ends and the curves agree only to the continuation's accuracy.

Two repairs make the arrangement what the mathematics says it is:

* a curve whose last chord, continued, meets the window's frame within :data:`SNAP_TOL`
  left the window there (the continuation keeps only the points inside): it is continued
  to the frame, so that no face leaks past its end;
* a curve that ends inside the window where its orbits shrank to zero amplitude (an LPC curve
  at a degenerate Hopf point, a TR curve at a double Hopf point) ends on a Hopf curve; the
  continuation stops a little before it (at 3 % of the largest amplitude), so that end is
  joined to the nearest point of another curve within :data:`SNAP_TOL`;
* faces smaller than :data:`MIN_AREA` (window units) are slivers between curves that run
  together (a torus curve leaving a Hopf curve at a double Hopf point); they are not regions.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Region", "regions_from_curves", "face_polygons", "states_at", "known_at",
           "stable_orbits_at",
           "EDGE_MARGIN", "SNAP_TOL", "MIN_AREA", "AGREEMENT", "EXTRA_SLICE_AREA"]

#: Samples within this distance of a face's boundary (window units) are not used.
EDGE_MARGIN = 2e-3
#: A curve end inside the window this close to another curve (window units) is joined to it.
SNAP_TOL = 0.03
#: Faces smaller than this (fraction of the window) are slivers, not regions.
MIN_AREA = 2e-4
#: Fraction of a face's samples that must agree for it to be classified.
AGREEMENT = 0.6
#: A type change of a slice's stable orbit (``SliceResult.morphs``) this close to a face
#: (window units) counts as inside it: the change is placed midway between two orbits of
#: the slice's branch, and may sit next to the fold or torus point where the stable run
#: ends on the face's boundary.
MORPH_MARGIN = 0.01
#: Faces at least this large (fraction of the window) that no slice crosses get a slice of
#: their own; smaller ones stay unsampled (not shaded).
EXTRA_SLICE_AREA = 5e-3


@dataclass(frozen=True)
class Region:
    """One face of the arrangement of the curves.

    Attributes
    ----------
    exterior : ndarray (K, 2)
        Boundary of the face, (V [m/s], Fz [N]).
    interiors : tuple of ndarray
        Holes (faces nested inside it are separate regions).
    sample : ndarray (2,)
        An interior point (V, Fz) of the face on a slice (or the representative point).
    straight_stable : bool
        Straight rolling is stable on the face (meaningful when classified).
    shimmy : tuple of str
        The stable shimmy types on the face ('psi', 'delta', 'beta'), sorted; two types
        joined by '/' ('beta/psi') are one stable shimmy whose type changes across the face
        (its orbits turn from one dominant DoF to the other with no bifurcation between).
        Two distinct stable orbits of such a group, one of which at least turns type, are
        named by the group's two types ('beta', 'psi'); see :func:`_merged_sample`.
    status : str
        'classified', 'unresolved' or 'unsampled'.
    n_samples : int
        Slice samples inside the face.
    agreement : float
        Fraction of the samples with the face's classification.
    area : float
        Area in window units (fraction of the window).
    votes : tuple of (str, int)
        The samples' labels (as :attr:`label` names them) and how many samples gave each,
        most first (empty in regions saved before they were recorded).
    """

    exterior: np.ndarray
    interiors: tuple[np.ndarray, ...]
    sample: np.ndarray
    straight_stable: bool
    shimmy: tuple[str, ...]
    status: str
    n_samples: int
    agreement: float
    area: float
    votes: tuple[tuple[str, int], ...] = ()

    @property
    def label(self) -> str:
        """'straight', 'psi', 'psi+delta', ... ('straight+psi' where both are stable)."""
        parts = (["straight"] if self.straight_stable else []) + list(self.shimmy)
        return "+".join(parts) if parts else "none"


def face_polygons(curves: Sequence, window) -> list:
    """The faces (shapely Polygons, window units) of the arrangement of ``curves`` (objects with
    ``a``, ``b`` and optionally ``closed``) inside ``window``, open ends snapped to the nearest
    other curve within :data:`SNAP_TOL`, slivers below :data:`MIN_AREA` dropped."""
    from shapely.geometry import LineString, Point, box
    from shapely.ops import nearest_points, polygonize, unary_union

    sa, sb = window.scales
    frame = box(0.0, 0.0, 1.0, 1.0)
    lines = []
    for c in curves:
        a = (np.asarray(c.a, float) - window.a_min) / sa
        b = (np.asarray(c.b, float) - window.b_min) / sb
        if a.size < 2:
            continue
        if getattr(c, "closed", False) and a.size > 2:
            a, b = np.append(a, a[0]), np.append(b, b[0])
        line = LineString(np.column_stack([a, b]))
        if line.length > 0.0:
            lines.append((line, bool(getattr(c, "closed", False))))
    pieces = [frame.boundary]
    joins = []
    for k, (line, closed) in enumerate(lines):
        pieces.append(line)
        if closed:
            continue
        others = unary_union([frame.boundary] + [ln for j, (ln, _) in enumerate(lines)
                                                  if j != k])
        coords = list(line.coords)
        for end, before in ((Point(coords[0]), coords[1]), (Point(coords[-1]), coords[-2])):
            e = (end.x, end.y)
            if frame.boundary.distance(end) < 1e-9 or others.distance(end) < 1e-12:
                # on the frame or on another curve to rounding: a step across it, so that
                # the union nodes the two (a point a rounding error off a line is no node)
                joins.append(LineString([e, _beyond(before, e)]))
                continue
            exit_ = _ray_to_frame(before, e)
            if exit_ is not None:
                # the curve left the window: its last chord goes on to the frame
                joins.append(LineString([e, _beyond(e, exit_)]))
                continue
            if others.distance(end) < SNAP_TOL:
                target = nearest_points(end, others)[1]
                joins.append(LineString([e, _beyond(e, (target.x, target.y))]))
    # the joins are not clipped: each ends a step past the line it meets (the step is a
    # dangle, which polygonize drops), where clipping could leave its end a rounding error
    # short of that line
    merged = unary_union([pc.intersection(frame) for pc in pieces] + joins)
    return [f for f in polygonize(merged) if f.area > MIN_AREA
            and frame.contains(f.representative_point())]


#: How far a join goes past the line it meets [window units].
_OVERSHOOT = 1e-9


def _beyond(p: tuple, q: tuple) -> tuple:
    """The point :data:`_OVERSHOOT` past q on the line from p through q."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    h = math.hypot(dx, dy)
    if h == 0.0:
        return q
    return (q[0] + _OVERSHOOT * dx / h, q[1] + _OVERSHOOT * dy / h)


def _ray_to_frame(before: tuple, end: tuple) -> tuple | None:
    """Where the chord from ``before`` to ``end`` (window units), continued beyond ``end``,
    meets the frame of the window, if within :data:`SNAP_TOL` of ``end``; else None."""
    dx, dy = end[0] - before[0], end[1] - before[1]
    h = math.hypot(dx, dy)
    if h == 0.0:
        return None
    dx, dy = dx / h, dy / h
    ts = []
    for e, d in ((end[0], dx), (end[1], dy)):
        if d > 0:
            ts.append((1.0 - e) / d)
        elif d < 0:
            ts.append(-e / d)
    t = min(ts) if ts else math.inf
    if not 0.0 <= t < SNAP_TOL:
        return None
    return (min(1.0, max(0.0, end[0] + t * dx)), min(1.0, max(0.0, end[1] + t * dy)))


def stable_orbits_at(slice_, V: float) -> list[tuple[str, frozenset, int]]:
    """The stable shimmy orbits of a slice at V [m/s], one per stable run through V:
    (the dominant DoF of the run's orbits at V, the types its orbits take along the whole
    run, the run's id on the slice). A run whose orbits turn from one type to another with
    no special point between is one stable shimmy whose type changes continuously
    (``SliceResult.pieces``); a slice without pieces has each interval of ``stable`` as a
    run of its one type."""
    pieces = getattr(slice_, "pieces", ())
    if not pieces:
        return [(t, frozenset((t,)), k) for k, (a, b, t) in enumerate(slice_.stable)
                if a <= V <= b]
    types: dict[int, set[str]] = {}
    for _, _, t, k in pieces:
        types.setdefault(k, set()).add(t)
    out: dict[int, tuple[str, frozenset, int]] = {}
    for a, b, t, k in pieces:
        if a <= V <= b and k not in out:
            out[k] = (t, frozenset(types[k]), k)
    return list(out.values())


def states_at(slice_, V: float) -> tuple[bool, tuple[str, ...]]:
    """(straight rolling stable, stable shimmy types) of a slice at V [m/s]: the type of each
    stable orbit is that of the orbits at V, not of most of its run (where an orbit of the
    slice has unknown stability, :func:`known_at` is False and this is no evidence)."""
    straight = any(a <= V <= b for a, b in slice_.straight_stable)
    shimmy = tuple(sorted({t for t, _, _ in stable_orbits_at(slice_, V)}))
    return straight, shimmy


def known_at(slice_, V: float) -> bool:
    """Whether the slice's states at V [m/s] are known: V is in no span of orbits whose
    multipliers failed their check (``slice_.unknown``)."""
    return not any(a <= V <= b for a, b in getattr(slice_, "unknown", ()))


def _samples(face, slices: Sequence, window) -> list[tuple[float, float, bool, tuple]]:
    """Slice samples inside a face: chord midpoints of each slice line, off the boundary:
    (V [m/s], Fz [N], straight rolling stable, stable shimmy types)."""
    return [smp[:4] for smp in _sample_orbits(face, slices, window)]


def _sample_orbits(face, slices: Sequence, window) -> list[tuple]:
    """:func:`_samples` with a fifth entry: each stable orbit at the sample as (its type
    there, the types its orbits take along its run: :func:`stable_orbits_at`)."""
    from shapely.geometry import LineString, Point

    sa, sb = window.scales
    out = []
    boundary = face.boundary
    for sl in slices:
        y = (sl.Fz - window.b_min) / sb
        if not 0.0 < y < 1.0:
            continue
        chord = face.intersection(LineString([(-0.01, y), (1.01, y)]))
        parts = getattr(chord, "geoms", [chord])
        for seg in parts:
            if seg.is_empty or seg.geom_type != "LineString" or seg.length < 4 * EDGE_MARGIN:
                continue
            xm = 0.5 * (seg.coords[0][0] + seg.coords[-1][0])
            if boundary.distance(Point(xm, y)) < EDGE_MARGIN:
                continue
            V = window.a_min + xm * sa
            if not known_at(sl, V):
                continue          # an orbit of unknown stability: not evidence either way
            straight, shimmy = states_at(sl, V)
            out.append((V, sl.Fz, straight, shimmy,
                        tuple((t, ts) for t, ts, _ in stable_orbits_at(sl, V))))
    return out


def _merged_types(face, slices: Sequence, window, samples: Sequence = ()) -> dict[str, str]:
    """Shimmy types that one stable orbit turns between, each mapped to the name of its
    group (``'beta/psi'``); empty if none does. A type change counts where a stable orbit of
    a slice turns type inside ``face`` (window units; ``SliceResult.morphs``) and where a
    stable orbit at one of the face's ``samples`` (:func:`_sample_orbits`) lies on a run
    whose orbits turn type along it, inside the face or not: the face's samples may then
    name that one orbit by either type."""
    from shapely.geometry import Point

    sa, sb = window.scales
    groups: list[set[str]] = []

    def join(types: set[str]) -> None:
        nonlocal groups
        touching = [g for g in groups if g & types]
        merged = set().union(types, *touching)
        groups = [g for g in groups if g not in touching] + [merged]

    near = face.buffer(MORPH_MARGIN)
    for sl in slices:
        y = (sl.Fz - window.b_min) / sb
        for v, lo, hi in getattr(sl, "morphs", ()):
            if near.contains(Point((v - window.a_min) / sa, y)):
                join({lo, hi})
    for smp in samples:
        for _, types in (smp[4] if len(smp) > 4 else ()):
            if len(types) > 1:
                join(set(types))
    return {t: "/".join(sorted(g)) for g in groups for t in g}


def _merged_sample(smp: tuple, rename: dict[str, str]) -> tuple[tuple, dict[str, int]]:
    """A sample (:func:`_sample_orbits`) with the types of each group of ``rename`` counted
    as one kind of shimmy: (the sample as ``(V, Fz, straight, shimmy)``, the number of
    distinct stable orbits of each group there). Orbits of one group with the same type at
    the sample and the same types along their runs count once (one orbit found on two
    branches, or two orbits the sample cannot tell apart, as types are counted without
    groups). A group of one orbit is named for the group (``'beta/psi'``: one stable shimmy
    whose type changes across the face); of as many orbits as the group has types, by those
    types (``'beta'``, ``'psi'``: two stable shimmies, one of which at least turns type);
    otherwise by the group's name once per orbit."""
    V, Fz, straight, shimmy = smp[:4]
    orbits = smp[4] if len(smp) > 4 else tuple((t, frozenset((t,))) for t in shimmy)
    found: dict[str, set] = {}
    for t, types in orbits:
        if t in rename:
            found.setdefault(rename[t], set()).add((t, types))
    counts = {g: len(o) for g, o in found.items()}
    names = {t for t in shimmy if t not in rename}
    out = list(names)
    for g, k in counts.items():
        members = g.split("/")
        out += [g] if k == 1 else members if k == len(members) else [g] * k
    return (V, Fz, straight, tuple(sorted(out))), counts


def _merged(orbits: list, rename: dict[str, str]) -> tuple[list, tuple, float] | None:
    """The samples with the groups of ``rename`` merged (:func:`_merged_sample`), their
    majority state and its agreement; None if a sample has more distinct stable orbits of a
    group than that state names (a slice may miss an orbit where its continuation failed,
    but it does not make one up: mu = 22 deg, a beta-to-psi change near (0.9 m/s, 2.19e5 N)
    beside a face whose sample at (11.8 m/s, 3.44e5 N) has beta- and psi-shimmy; at its
    other sample, (36.5 m/s, 2.81e5 N), simulations from different starts reach both, two
    orbits of 12.7 and 10.6 Hz)."""
    merged = [_merged_sample(smp, rename) for smp in orbits]
    samples = [m for m, _ in merged]
    state, agreement = _vote(samples)
    winner = next(c for m, c in merged if (m[2], m[3]) == state)
    if any(k > winner.get(g, 0) for _, c in merged for g, k in c.items()):
        return None
    return samples, state, agreement


def _vote(samples: list) -> tuple[tuple, float]:
    votes = _votes(samples)
    state = max(votes, key=lambda k: (votes[k], k))
    return state, votes[state] / len(samples)


def _votes(samples: list) -> dict[tuple, int]:
    votes: dict[tuple, int] = {}
    for smp in samples:
        votes[(smp[2], smp[3])] = votes.get((smp[2], smp[3]), 0) + 1
    return votes


def _label(straight: bool, shimmy: tuple) -> str:
    parts = (["straight"] if straight else []) + list(shimmy)
    return "+".join(parts) if parts else "none"


def regions_from_curves(curves: Sequence, slices: Sequence, window, *,
                        extra_slice: Callable[[float], object] | None = None
                        ) -> tuple[list[Region], list]:
    """The faces of the arrangement of ``curves`` in ``window``, classified from ``slices``.

    Parameters
    ----------
    curves : sequence
        Hopf, LPC and TR curves (with ``a`` = V [m/s], ``b`` = Fz [N]).
    slices : sequence of SliceResult
        One-parameter slices (``Fz``, ``straight_stable``, ``stable``), clipped to the window.
    window : Window
        V by Fz.
    extra_slice : callable, optional
        ``Fz -> SliceResult``: a slice to compute through a face of at least
        :data:`EXTRA_SLICE_AREA` that no slice crosses (at the Fz of the face's representative
        point). Its results are returned too.

    Returns
    -------
    (regions, new_slices)
    """
    sa, sb = window.scales
    faces = face_polygons(curves, window)
    regions: list[Region] = []
    new_slices: list = []
    for face in faces:
        orbits = _sample_orbits(face, list(slices) + new_slices, window)
        if not orbits and extra_slice is not None and face.area >= EXTRA_SLICE_AREA:
            rp = face.representative_point()
            sl = extra_slice(window.b_min + rp.y * sb)
            if sl is not None:
                new_slices.append(sl)
                orbits = _sample_orbits(face, [sl], window)
        samples = [smp[:4] for smp in orbits]
        agreement = 0.0
        if samples:
            state, agreement = _vote(samples)
            if agreement < AGREEMENT:
                # types one stable orbit turns between count as one
                rename = _merged_types(face, list(slices) + new_slices, window, orbits)
                merged = _merged(orbits, rename) if rename else None
                if merged is not None and merged[2] >= AGREEMENT:
                    samples, state, agreement = merged
            status = "classified" if agreement >= AGREEMENT else "unresolved"
            # of the samples with that state, the one nearest the face's centre stands for it
            cx, cy = face.centroid.x, face.centroid.y
            V, Fz, straight, shimmy = min(
                (smp for smp in samples if (smp[2], smp[3]) == state),
                key=lambda smp: math.hypot((smp[0] - window.a_min) / sa - cx,
                                           (smp[1] - window.b_min) / sb - cy))
            sample = np.array([V, Fz])
        else:
            rp = face.representative_point()
            sample = np.array([window.a_min + rp.x * sa, window.b_min + rp.y * sb])
            straight, shimmy, status = False, (), "unsampled"
        ext = np.asarray(face.exterior.coords)
        ints = tuple(np.asarray(r.coords) for r in face.interiors)

        def to_phys(P: np.ndarray) -> np.ndarray:
            return np.column_stack([window.a_min + P[:, 0] * sa, window.b_min + P[:, 1] * sb])

        regions.append(Region(exterior=to_phys(ext), interiors=tuple(to_phys(r) for r in ints),
                              sample=sample, straight_stable=bool(straight),
                              shimmy=tuple(shimmy), status=status, n_samples=len(samples),
                              agreement=float(agreement), area=float(face.area),
                              votes=tuple(sorted(((_label(*k), n) for k, n in
                                                  _votes(samples).items()),
                                                 key=lambda t: (-t[1], t[0])))))
    return regions, new_slices
