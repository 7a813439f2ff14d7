"""Faces and curves of the (V, Fz) diagram that issue 28 found wrong: orbits of unknown
stability voting on a face and curves drawn with long chords and kinks (the fold next to a
degenerate Hopf point that no branch was started at: tests/test_diagram_fold_starts.py)."""

from __future__ import annotations

import numpy as np
import pytest

from analyses.diagram2d import (
    CURVE_CHORD_MAX,
    SliceResult,
    curve_defects,
)
from analyses.regions import known_at, regions_from_curves
from reduced_model import Parameters

from _regions import WINDOW
from _regions import VerticalLine as _Line


def _slice(fz: float, psi: bool, unknown=()) -> SliceResult:
    return SliceResult(Fz=fz, straight_stable=((175.0, 350.0),),
                       stable=((0.05, 175.0, "psi"),) if psi else (), special=(("H", 175.0),),
                       n_branches=1, unknown=tuple(unknown))


def test_orbits_of_unknown_stability_do_not_vote() -> None:
    # the face V < 175 m/s: four slices see stable psi-shimmy; four others have no stable
    # orbit there only because their orbits' multipliers failed the accuracy check
    # (SliceResult.unknown): they are no evidence, the face is psi (agreement 1)
    good = [_slice(fz, True) for fz in (1e5, 3e5, 5e5, 7e5)]
    bad = [_slice(fz, False, unknown=((0.05, 175.0),)) for fz in (2e5, 4e5, 6e5, 8e5)]
    regions, _ = regions_from_curves([_Line(175.0)], good + bad, WINDOW)
    (left,) = [r for r in regions if r.sample[0] < 175.0]
    assert left.status == "classified" and left.shimmy == ("psi",)
    assert left.n_samples == 4 and left.agreement == 1.0
    # counted as evidence (no unknown span) the same slices split the face 50/50
    worse = [_slice(fz, False) for fz in (2e5, 4e5, 6e5, 8e5)]
    regions, _ = regions_from_curves([_Line(175.0)], good + worse, WINDOW)
    (left,) = [r for r in regions if r.sample[0] < 175.0]
    assert left.status == "unresolved" and left.agreement == 0.5
    assert not known_at(bad[0], 100.0) and known_at(bad[0], 200.0) and known_at(good[0], 100.0)


def test_curve_defects_finds_chords_and_kinks() -> None:
    # a straight, finely sampled curve has none; a chord of 0.3 window units and a right
    # angle are found (window units: V / 349.95 m/s, Fz / 1e6 N)
    t = np.linspace(0.0, 1.0, 101)
    assert curve_defects(50 + 100 * t, 2e5 + 3e5 * t, WINDOW) == []
    # (the mu = 20 torus curve of issue 28: straight from (115, 2.2e5) to (140, 5.2e5))
    long = curve_defects(np.array([115.0 - 25 / 30, 115.0, 140.0, 140.0 + 25 / 60]),
                         np.array([2.1e5, 2.2e5, 5.2e5, 5.25e5]), WINDOW)
    assert len(long) == 1 and "from (V, Fz) = (115 m/s, 2.2e+05 N)" in long[0]
    assert 0.3 > CURVE_CHORD_MAX
    kink = curve_defects(np.array([100.0, 105.0, 105.0]), np.array([5e5, 5e5, 5.05e5]),
                         WINDOW)
    assert len(kink) == 1 and "turn of 90 deg" in kink[0]


def test_a_curve_that_left_the_window_is_continued_to_the_frame() -> None:
    # diagram --mu 0: the LPC curve near V = 5 m/s ends at Fz = 9.855e5 N (its last point
    # inside the window), 0.0145 window units below the frame; continued along its last chord
    # it closes the face left of it, which otherwise leaked past its end into the face on its
    # right (one 'unresolved' face of 15.7 % of the window)
    from analyses.regions import face_polygons

    class _Open:
        closed = False

        def __init__(self, a, b) -> None:
            self.a, self.b = np.array(a), np.array(b)

    # a second curve 0.01 window units to its right ends 0.016 below the frame: each end
    # is nearer the other curve than the frame, and joined to each other they left a gap
    # under the frame through which the faces left of the first and right of the second met
    first = _Open([175.0, 175.0], [0.0, 0.9855e6])
    second = _Open([178.4995, 178.4995], [0.5e6, 0.984e6])
    faces = face_polygons([first, second], WINDOW)
    assert sorted(round(f.area, 3) for f in faces) == [0.005, 0.495, 0.5]


def test_a_stable_interval_bounded_off_every_curve_is_an_open_item() -> None:
    from analyses.diagram2d import BOUNDARY_OPEN_TOL, BoundaryCheck, Diagram2D
    far = BoundaryCheck(Fz=9.792e5, V=11.8, type="TR", curve_type="tr", distance=0.0194)
    near = BoundaryCheck(Fz=8.125e5, V=10.54, type="TR", curve_type="tr", distance=0.0039)
    d = Diagram2D(params=Parameters(mu=0.0), window=WINDOW, hopf_curves=(), lpc_curves=(),
                  tr_curves=(), codim2=(), slices=(), boundary=(far, near))
    (item,) = d.open_items()
    assert near.distance < BOUNDARY_OPEN_TOL < far.distance
    assert "(11.8 m/s, 9.792e+05 N)" in item and "torus (TR) curve" in item


def test_a_curve_end_snapped_onto_a_slanted_curve_splits_the_face() -> None:
    # a curve from the top of the window ending 0.003 window units above a slanted curve
    # across the window: snapped onto it, it splits the face above into two (3 faces). The
    # snap's end, computed as the nearest point of the slanted line, lies a rounding error
    # off it; before the joins went a step past, half of these configurations came out as
    # 2 faces (the curve a dangle), among them the mu = 0 atlas panel's LPC curve at its
    # degenerate Hopf point
    from analyses.regions import face_polygons

    class _Open:
        closed = False

        def __init__(self, a, b) -> None:
            self.a, self.b = np.array(a, float), np.array(b, float)

    sa, _ = WINDOW.scales
    rng = np.random.default_rng(1)
    for _ in range(40):
        y0, y1 = rng.uniform(0.2, 0.8, 2)
        x = rng.uniform(0.3, 0.7)
        slanted = _Open([WINDOW.a_min, WINDOW.a_max], [y0 * 1e6, y1 * 1e6])
        y = y0 + (y1 - y0) * x + 0.003
        down = _Open([WINDOW.a_min + 0.2 * sa, WINDOW.a_min + x * sa], [1e6, y * 1e6])
        faces = face_polygons([slanted, down], WINDOW)
        assert len(faces) == 3
        assert sum(f.area for f in faces) == pytest.approx(1.0, abs=1e-6)


def test_a_curve_is_cut_where_its_corrector_jumped_onto_another() -> None:
    # atlas mu = 22 (16 slices): an LPC curve ran from (250 m/s, 3.18e5 N) to (151.3 m/s,
    # 8.489e5 N) in steps below 0.03 window units, then its next point was (44.7 m/s,
    # 5.245e5 N), 0.445 window units away, on another fold curve; the part through its seed
    # is kept, up to the jump
    from analyses.diagram2d import cut_at_jumps
    from continuation import CycleCurve, Status
    t = np.linspace(0.0, 1.0, 30)
    a = np.concatenate([250.0 - 98.7 * t, [44.72, 44.69]])
    b = np.concatenate([3.18e5 + 5.309e5 * t, [5.245e5, 5.247e5]])
    M = a.size
    c = CycleCurve(type="LPC", param_names=("V", "Fz"), p=np.zeros(3), a=a, b=b,
                   period=np.full(M, 0.09), theta=np.full(M, np.nan), amplitude=np.ones(M),
                   mesh=np.tile(np.linspace(0, 1, 3), (M, 1)), profiles=np.zeros((M, 9, 2)),
                   ncol=4, closed=False, end_reason="zero_amplitude/joined",
                   status=Status.COMPLETED, message="m")
    cut, why = cut_at_jumps(c, (246.6, 3.36e5), WINDOW)
    assert cut.a.tolist() == a[:30].tolist() and cut.profiles.shape == (30, 9, 2)
    assert len(why) == 1 and "0.445 window units" in why[0] and why[0] in cut.message
    same, none = cut_at_jumps(cut, (246.6, 3.36e5), WINDOW)
    assert same is cut and none == []


class _Branch:
    """A branch in V of stable orbits whose dominant DoF changes at its 4th orbit."""

    def __init__(self) -> None:
        self.param = np.array([10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
        self.n_unstable = np.array([0, 0, 0, 0, 0, 1])
        self.dominant_dof = ("beta", "beta", "beta", "psi", "psi", "psi")


def test_type_change_of_a_stable_orbit_is_found_and_named() -> None:
    # a stable run whose dominant DoF turns from beta to psi between V = 30 and 40 m/s is a
    # 'morph' at 35 m/s; between a stable and an unstable orbit it is not
    from analyses.diagram2d import _morphs
    assert _morphs(_Branch()) == [(35.0, "beta", "psi")]
    br = _Branch()
    br.n_unstable = np.array([0, 0, 0, 1, 1, 1])
    assert _morphs(br) == []
    # a face whose slices' stable orbit turns from beta to psi at V = 35 or 150 m/s (the
    # samples, at the chords' midpoints near 87 m/s, split 2:2) with no curve between: one
    # stable shimmy whose type changes across the face, classified 'beta/psi'; the same
    # samples without the type change seen on a slice stay unresolved
    import dataclasses

    from analyses.diagram2d import Diagram2D

    def slices(morph: bool, fzs=(1e5, 3e5, 5e5, 7e5), vs=(35.0, 150.0, 35.0, 150.0)):
        return [SliceResult(Fz=fz, straight_stable=(), special=(("H", 175.0),),
                            stable=((0.05, v, "beta"), (v, 175.0, "psi")), n_branches=1,
                            morphs=((v, "beta", "psi"),) if morph else ())
                for fz, v in zip(fzs, vs)]

    def left_face(sl):
        regions, _ = regions_from_curves([_Line(175.0)], sl, WINDOW)
        (left,) = [r for r in regions if r.sample[0] < 175.0]
        return left

    left = left_face(slices(True))
    assert left.status == "classified" and left.shimmy == ("beta/psi",)
    assert left.agreement == 1.0 and left.label == "beta/psi"
    assert left_face(slices(False)).status == "unresolved"
    # with three more slices of delta-shimmy alone the merged majority is 4/7 < 60 %:
    # unresolved, and the open item names the type change and where it was seen
    delta = [SliceResult(Fz=fz, straight_stable=(), special=(("H", 175.0),),
                         stable=((0.05, 175.0, "delta"),), n_branches=1)
             for fz in (2e5, 4e5, 6e5)]
    sl = slices(True) + delta
    left = left_face(sl)
    assert left.status == "unresolved" and left.agreement == pytest.approx(3 / 7)
    d = Diagram2D(params=Parameters(mu=0.0), window=WINDOW, hopf_curves=(), lpc_curves=(),
                  tr_curves=(), codim2=(), slices=tuple(sl), boundary=(),
                  regions=(left,))
    (item,) = d.open_items()
    assert "turns from beta- to psi-shimmy" in item and "on 4 slice(s)" in item
    assert "(35 m/s, 1e+05 N)" in item and "(3 x delta, 2 x beta, 2 x psi: " in item
    # a curve that stops inside the face (a corrector failure) is named as well
    stub = dataclasses.make_dataclass("Stub", ["a", "b", "message"])(
        np.array([100.0, 100.0]), np.array([9e5, 5e5]),
        "backward: corrector failed at (V, Fz) = (100, 5e5); forward: left the window")
    (item,) = dataclasses.replace(d, pd_curves=(stub,)).open_items()
    assert "the PD curve through (100 m/s, 5e+05 N) ends inside it (a corrector failure" in item


def test_types_stable_at_once_on_a_sample_are_not_merged() -> None:
    # the same face as above (the type change seen on every slice), but one slice's sample
    # has beta- and psi-shimmy stable at once (two orbits: at mu = 22 deg, (11.8 m/s,
    # 3.44e5 N), simulations reach beta-shimmy at 12.5 Hz and psi-shimmy at 10.4 Hz): beta
    # and psi are then no single stable shimmy of the face, which stays unresolved
    sl = [SliceResult(Fz=fz, straight_stable=(), special=(("H", 175.0),),
                      stable=((0.05, v, "beta"), (v, 175.0, "psi")), n_branches=1,
                      morphs=((v, "beta", "psi"),))
          for fz, v in zip((1e5, 3e5, 5e5), (35.0, 150.0, 35.0))]
    sl.append(SliceResult(Fz=7e5, straight_stable=(), special=(("H", 175.0),),
                          stable=((0.05, 175.0, "beta"), (0.05, 175.0, "psi")),
                          n_branches=2))
    regions, _ = regions_from_curves([_Line(175.0)], sl, WINDOW)
    (left,) = [r for r in regions if r.sample[0] < 175.0]
    assert left.status == "unresolved" and left.agreement == pytest.approx(0.5)
    assert dict(left.votes) == {"psi": 2, "beta": 1, "beta+psi": 1}
