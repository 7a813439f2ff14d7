"""Branches of a diagram's slice started at an LPC-curve crossing from the fold itself
(:func:`analyses.diagram2d._fill_job`): the fold located on the slice on the LPC curve's
defining system (Fz fixed, V free), then continued both ways along its tangent.

The crossing here is the one of ``diagram --mu 0`` at Fz = 437500 N: the LPC curve from the
degenerate Hopf point at (210.7 m/s, 4.268e5 N) crosses the slice at V = 207.32 m/s, 1 m/s
from the slice's Hopf point at 206.32 m/s, and no branch of the slice has the fold (its
orbits are small: the slice's branch from the Hopf point misses it). The curve's point next to
the slice (25 intervals, V = 207.43 m/s) is saved in tests/data/lpc_crossing_mu0_dh.npz, as
:func:`analyses.diagram2d._lpc_crossings` hands it over in that run. Orbit guesses from it at
fixed V did not start a branch there (the fold's Jacobian at fixed V is singular), and the
branch used to be started from the Hopf point instead.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import analyses.diagram2d as d2
from analyses.bifurcation import hopf_points
from continuation import Window
from reduced_model import Parameters

WINDOW = Window(0.05, 350.0, 0.0, 1e6)
DATA = Path(__file__).resolve().parent / "data" / "lpc_crossing_mu0_dh.npz"


def test_fold_next_to_a_degenerate_hopf_point_is_started_from_the_fold() -> None:
    """The crossing's branch starts at its fold (its LPC point, index 0) at V = 207.3 m/s
    (to the 0.05 m/s the crossing's interpolation on the curve gives) and runs both ways:
    one side to the slice's Hopf point (206.32 m/s, located on the Hopf system, 1e-3), the
    other down to the Hopf point near V = 3 m/s; no note."""
    z = np.load(DATA)
    crossing = (float(z["v_cross"]), float(z["v"]), float(z["period"]), z["mesh"],
                int(z["ncol"]), z["profile"])
    params = Parameters(mu=0.0)
    branches, origins, notes = d2._fill_job((params.to_dict(), 437500.0, [], [crossing],
                                             WINDOW, 20))
    assert not notes and origins == ["LPC curve crossing V=207.3"]
    (br,) = branches
    lpc = [s for s in br.special_points if s.type == "LPC"]
    assert len(lpc) == 1
    assert lpc[0].param == pytest.approx(float(z["v_cross"]), abs=0.05)
    assert lpc[0].param == pytest.approx(207.3, abs=0.05)
    assert not br.closed
    ends = sorted([br.param[0], br.param[-1]])
    scan = hopf_points(params, 437500.0, 0.05, 350.0, labels=False)
    h = min(scan.hopf, key=lambda h: abs(h.param - 206.3))
    assert h.param == pytest.approx(206.32, abs=0.01)
    assert ends[1] == pytest.approx(h.param, abs=1e-3)
    assert [s.type for s in br.special_points].count("H") >= 1
    assert ends[0] < 5.0


def test_a_crossing_that_starts_no_branch_is_an_open_item(tmp_path) -> None:
    """An LPC-curve crossing at which no branch could be started (here the sentence
    :func:`_fill_job` writes for the atlas's mu = 24 deg panel, Fz = 843750 N) is an open
    item of the diagram, saved and loaded with it; a diagram saved before such crossings were
    recorded loads with none."""
    why = ("Fz = 843750 N: LPC curve crosses at V = 162 but no branch could be started there "
           "(its fold on the slice is a fold of the curve's 25-interval orbits only (at V = "
           "162 m/s): on 80 intervals none was located next to it)")
    d = d2.Diagram2D(params=Parameters(mu=24.0), window=Window(0.05, 350.0, 0.0, 1e6),
                     hopf_curves=(), lpc_curves=(), tr_curves=(), codim2=(), slices=(),
                     boundary=(), unstarted_crossings=(why,))
    (item,) = d.open_items()
    assert item.startswith(why) and "checked by no branch" in item
    d.save(tmp_path / "d.npz")
    back = d2.Diagram2D.load(tmp_path / "d.npz")
    assert back.unstarted_crossings == (why,) and back.open_items() == [item]
    assert d2.Diagram2D(params=Parameters(mu=24.0), window=Window(0.05, 350.0, 0.0, 1e6),
                        hopf_curves=(), lpc_curves=(), tr_curves=(), codim2=(), slices=(),
                        boundary=()).open_items() == []
