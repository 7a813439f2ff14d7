"""A face's samples name each stable orbit by its type at the sample's V, and samples that
differ only because one stable run turns type along V are one attractor (issue 28: the
face of mu = 7 deg around (134.9 m/s, 4.06e5 N), whose psi vote came from a run over
3.2-210.6 m/s labelled by the type of most of its orbits while its orbits there are
beta-dominated)."""

from __future__ import annotations

import numpy as np
import pytest

from analyses.diagram2d import SliceResult, _stable_runs
from analyses.regions import regions_from_curves, stable_orbits_at, states_at

from _regions import WINDOW
from _regions import VerticalLine as _Line


class _Point:
    def __init__(self, type_, index, param) -> None:
        self.type, self.index, self.param = type_, index, param


class _Branch:
    """A branch in V: orbits at ``param`` [m/s] with ``n_unstable`` and ``dominant_dof``
    and special points ``(type, index, V)``."""

    def __init__(self, param, n_unstable, dof, special=()) -> None:
        self.param = np.asarray(param, float)
        self.n_unstable = np.asarray(n_unstable)
        self.stable = self.n_unstable == 0
        self.dominant_dof = tuple(dof)
        self.special_points = [_Point(*sp) for sp in special]
        self.closed = False
        self.period = np.ones(self.param.size)


def _left(slices):
    regions, _ = regions_from_curves([_Line(175.0)], slices, WINDOW)
    (left,) = [r for r in regions if r.sample[0] < 175.0]
    return left


def _sl(fz, stable, pieces=(), morphs=()):
    return SliceResult(Fz=fz, straight_stable=((175.0, 350.0),), stable=tuple(stable),
                       special=(("H", 175.0),), n_branches=2, pieces=tuple(pieces),
                       morphs=tuple(morphs))


def test_stable_runs_are_cut_where_their_orbits_turn_type() -> None:
    # ten stable orbits at 10, 20, ..., 100 m/s: psi, psi, psi, beta x 5, psi, psi; a
    # Hopf point at the first orbit, a fold beyond the last (at 104 m/s, between the 10th
    # and 11th): cut midway between 30 and 40 and between 80 and 90 m/s
    br = _Branch(list(np.arange(10.0, 101.0, 10.0)) + [108.0], [0] * 10 + [1],
                 ["psi"] * 3 + ["beta"] * 5 + ["psi"] * 3, [("H", 0, 10.0), ("LPC", 10, 104.0)])
    assert _stable_runs(br) == [[(10.0, 35.0, "psi"), (35.0, 85.0, "beta"),
                                 (85.0, 104.0, "psi")]]
    # one type throughout: one piece; an untyped orbit is skipped (cut between its
    # neighbours)
    one = _Branch([10.0, 20.0, 30.0], [0, 0, 0], ["delta"] * 3)
    assert _stable_runs(one) == [[(10.0, 30.0, "delta")]]
    gap = _Branch([10.0, 20.0, 30.0, 40.0], [0, 0, 0, 0], ["beta", "beta", "", "psi"])
    assert _stable_runs(gap) == [[(10.0, 30.0, "beta"), (30.0, 40.0, "psi")]]
    # an S-shaped branch (mu = 7 deg, Fz = 4.0625e5 N): stable psi orbits from 10 to
    # 110 m/s, a fold at 112, unstable back to 85, a fold at 84, then stable again to 180
    # with beta-dominated orbits between 90 and 160 m/s. stable_intervals merges the two
    # overlapping runs into one psi interval 10-180 m/s; as runs they are two orbits, and
    # at 134.9 m/s only the second is stable there, beta-shimmy
    v = [10.0, 60.0, 110.0, 100.0, 90.0, 86.0, 90.0, 100.0, 130.0, 160.0, 170.0, 180.0]
    nu = [0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0]
    dof = ["psi"] * 7 + ["beta"] * 3 + ["psi"] * 2
    s_br = _Branch(v, nu, dof, [("LPC", 3, 112.0), ("LPC", 6, 84.0)])
    assert _stable_runs(s_br) == [[(10.0, 112.0, "psi")],
                                  [(84.0, 95.0, "psi"), (95.0, 165.0, "beta"),
                                   (165.0, 180.0, "psi")]]
    # a closed branch (an isola) whose first (= last) orbit is inside a stable run: the
    # run through it is one run, 17.5-32.5 m/s (its ends midway to the unstable orbits),
    # psi up to 27.5 m/s and beta beyond
    loop = _Branch([25.0, 30.0, 35.0, 30.0, 20.0, 15.0, 20.0, 25.0],
                   [0, 0, 1, 1, 1, 1, 0, 0],
                   ["psi", "beta", "beta", "beta", "psi", "psi", "psi", "psi"])
    loop.closed = True
    assert _stable_runs(loop) == [[(17.5, 27.5, "psi"), (27.5, 32.5, "beta")]]


def test_a_sample_names_the_local_type_of_a_run_typed_psi_by_most_of_its_orbits() -> None:
    # the mu = 7 deg face: on the slice at 3e5 N a stable run over 0.05-175 m/s (run 1) has
    # psi-dominated orbits below 30 and above 160 m/s and beta-dominated ones between (its
    # interval in ``stable`` labelled psi, as by the type of most of its orbits); with it,
    # a beta-shimmy (run 0) and a delta-shimmy (run 2). The slice at 7e5 N has beta and delta.
    # The samples are at the chords' midpoint, 87.5 m/s, where run 1 is beta: both samples
    # are beta+delta, the face is classified so with agreement 1
    a = _sl(3e5, [(0.05, 175.0, "beta"), (0.05, 175.0, "psi"), (0.05, 175.0, "delta")],
            pieces=[(0.05, 175.0, "beta", 0), (0.05, 30.0, "psi", 1),
                    (30.0, 160.0, "beta", 1), (160.0, 175.0, "psi", 1),
                    (0.05, 175.0, "delta", 2)])
    b = _sl(7e5, [(0.05, 175.0, "beta"), (0.05, 175.0, "delta")],
            pieces=[(0.05, 175.0, "beta", 0), (0.05, 175.0, "delta", 1)])
    assert states_at(a, 87.5) == (False, ("beta", "delta"))
    assert states_at(a, 20.0) == (False, ("beta", "delta", "psi"))
    assert sorted(stable_orbits_at(a, 87.5))[0] == ("beta", frozenset({"beta"}), 0)
    left = _left([a, b])
    assert left.status == "classified" and left.label == "beta+delta"
    assert left.agreement == 1.0 and dict(left.votes) == {"beta+delta": 2}
    # without the pieces (slices saved before them) the run is psi at 87.5 m/s and beta
    # and psi are stable at once there: the face stays unresolved (1 vote each)
    import dataclasses
    old = _left([dataclasses.replace(a, pieces=()), dataclasses.replace(b, pieces=())])
    assert old.status == "unresolved" and old.agreement == 0.5


def test_samples_on_either_side_of_a_runs_type_change_are_one_attractor() -> None:
    # four slices with one stable run each over 0.05-175 m/s that turns from beta to psi at
    # 150 m/s (1e5, 3e5 N) or at 35 m/s (5e5, 7e5 N): the samples at 87.5 m/s are beta,
    # beta, psi, psi (2:2, no majority). No type change is recorded inside the face as a
    # morph (``morphs`` empty): the runs through the samples show it. One stable shimmy
    # whose type changes across the face: 'beta/psi', agreement 1
    sl = [_sl(fz, [(0.05, 175.0, "psi" if v < 87.5 else "beta")],
              pieces=[(0.05, v, "beta", 0), (v, 175.0, "psi", 0)])
          for fz, v in ((1e5, 150.0), (3e5, 150.0), (5e5, 35.0), (7e5, 35.0))]
    assert [states_at(s, 87.5)[1] for s in sl] == [("beta",), ("beta",), ("psi",), ("psi",)]
    left = _left(sl)
    assert left.status == "classified" and left.label == "beta/psi"
    assert left.agreement == 1.0
    # runs that keep one type (beta on two slices, psi on two) are no such attractor:
    # unresolved, 2:2
    kept = [_sl(fz, [(0.05, 175.0, t)], pieces=[(0.05, 175.0, t, 0)])
            for fz, t in ((1e5, "beta"), (3e5, "beta"), (5e5, "psi"), (7e5, "psi"))]
    left = _left(kept)
    assert left.status == "unresolved" and left.agreement == 0.5
    # a sample with a psi-shimmy beside the beta-type orbit of the turning run has two
    # distinct orbits of the group at once: beta and psi are no single state, unresolved
    sl[0] = _sl(1e5, [(0.05, 175.0, "beta"), (0.05, 175.0, "psi")],
                pieces=[(0.05, 150.0, "beta", 0), (150.0, 175.0, "psi", 0),
                        (0.05, 175.0, "psi", 1)])
    left = _left(sl)
    assert left.status == "unresolved"
    assert dict(left.votes) == {"beta": 1, "psi": 2, "beta+psi": 1}
    assert left.agreement == pytest.approx(0.5)
    # its open item names the run that turns type through a sample
    from analyses.diagram2d import Diagram2D
    from reduced_model import Parameters
    d = Diagram2D(params=Parameters(mu=0.0), window=WINDOW, hopf_curves=(), lpc_curves=(),
                  tr_curves=(), codim2=(), slices=tuple(sl), boundary=(), regions=(left,))
    (item,) = d.open_items()
    assert ("the stable beta-shimmy at its sample (87.52 m/s, 1e+05 N) lies on a run of its "
            "slice whose orbits turn between beta and psi along it") in item


def test_two_orbits_of_a_group_are_counted_not_merged_into_one() -> None:
    # the mu = 24 deg face around (57.7 m/s, 2.29e5 N): one sample has a beta- and a
    # psi-shimmy (two runs of one type each), another a psi-shimmy and a second orbit that
    # is psi-dominated there but turns to beta-shimmy further along its run (at 120 m/s).
    # Without majority (1:1) the types beta and psi are one group; both samples have two
    # distinct orbits of it: 'beta+psi', agreement 1
    a = _sl(2e5, [(0.05, 175.0, "beta"), (0.05, 175.0, "psi")],
            pieces=[(0.05, 175.0, "beta", 0), (0.05, 175.0, "psi", 1)])
    b = _sl(6e5, [(0.05, 175.0, "psi"), (0.05, 175.0, "psi")],
            pieces=[(0.05, 175.0, "psi", 0), (0.05, 120.0, "psi", 1),
                    (120.0, 175.0, "beta", 1)])
    assert states_at(b, 87.5) == (False, ("psi",))
    left = _left([a, b])
    assert left.status == "classified" and left.label == "beta+psi"
    assert left.agreement == 1.0 and dict(left.votes) == {"beta+psi": 2}
    # a third sample with the turning orbit alone, beta-dominated there (its psi-shimmy
    # missed: votes 1:1:1), has fewer orbits of the group, no more: the majority 2/3 stands
    c = _sl(8e5, [(0.05, 175.0, "beta")],
            pieces=[(0.05, 60.0, "psi", 0), (60.0, 175.0, "beta", 0)])
    left = _left([a, b, c])
    assert left.status == "classified" and left.label == "beta+psi"
    assert left.agreement == pytest.approx(2 / 3)
    assert dict(left.votes) == {"beta+psi": 2, "beta/psi": 1}
    # the same orbit found on two branches (the same type at the sample and along the run)
    # counts once: b with its turning run twice is still two orbits of the group
    b2 = _sl(6e5, b.stable + ((0.05, 175.0, "psi"),),
             pieces=b.pieces + ((0.05, 120.0, "psi", 2), (120.0, 175.0, "beta", 2)))
    left = _left([a, b2])
    assert left.status == "classified" and left.label == "beta+psi"
