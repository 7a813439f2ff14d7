"""The studies of the gear, written once for any model (:class:`gear.model.Model`: the
reduced model, the multibody gear, a variant of either).

* :mod:`.bifurcation` - straight rolling in V and its Hopf points (:func:`hopf_points`), every
  periodic-orbit branch in V with the isola search (:func:`bifurcation_diagram`);
* :mod:`.discovery` - branches from Hopf points and from orbits found by simulation;
* :mod:`.diagram2d` - the (V, Fz) diagram: slices, Hopf, fold and torus curves, regions;
* :mod:`.regions` - the shimmy regions between the curves; :mod:`.proximity` - "is this the
  same point or curve?" in the window's scales;
* :mod:`.atlas` - diagrams over mu; :mod:`.operations` - take-off and landing risk, damper
  sizing;
* :mod:`.validation` - the paper's numbers reproduced; :mod:`.runs`, :mod:`.plotting`,
  :mod:`.plotting2d`, :mod:`.interactive` - saved runs and their figures;
  :mod:`.workers` - the process pool of the studies.

Each study takes ``params`` and ``model=`` (default: the reduced model); see
docs/architecture.md.
"""
