"""The gear: what the reduced and the multibody model of the dual-wheel main landing gear
(Howcroft et al. 2013) share, depending on neither.

* :mod:`.parameters` - Table 1 as a validated, immutable :class:`Parameters` with units, the
  operating envelope;
* :mod:`.geometry` - the section 2.3 geometry (points, axes, strut-bottom deflections);
* :mod:`.observables` - psi [deg], delta~, beta~, lambda [mm] and the units of tables;
* :mod:`.dof` - the DoF vocabulary (psi, delta, beta) and the shimmy-type classifier (the
  largest share of oscillation energy);
* :mod:`.tire` - the tyre's constitutive laws (2.5)-(2.6);
* :mod:`.freeplay` - the torsion link's freeplay law (and its compiled scalar form);
* :mod:`.timeseries`, :mod:`.signals` - simulation results (initial offsets, impulses, the
  steady-state window and its shimmy type), as both models' simulations return them;
* :mod:`.modal` - the eigen-analyses' shared part (modes, their queries, mode families);
* :mod:`.model` - the model protocol.

It depends on the continuation engine only (its errors, io and kernel cache); see
docs/architecture.md.
"""

# first: the kernels' disk cache keyed on the sources they share (continuation.kernel_cache)
from continuation.kernel_cache import share_compiled_code

share_compiled_code(__path__[0])

from continuation.io import set_program_name  # noqa: E402

from .dof import DOFS, dominant_dof, dominant_dof_of_mode, dominant_dof_of_orbit
from .geometry import Geometry
from .observables import OBSERVABLES, gear_units, observables
from .parameters import (
                         OPERATING_ENVELOPE,
                         V_MIN_DEFAULT,
                         OperatingEnvelope,
                         Parameters,
                         current_envelope,
                         operating_envelope,
                         validate_operating_point,
)

# results saved by the gear's packages name the program in their messages
set_program_name("mlg-shimmy")

__all__ = [
    "DOFS", "Geometry", "OBSERVABLES", "OPERATING_ENVELOPE", "OperatingEnvelope", "Parameters",
    "V_MIN_DEFAULT", "current_envelope", "dominant_dof", "dominant_dof_of_mode",
    "dominant_dof_of_orbit", "gear_units", "observables", "operating_envelope",
    "validate_operating_point",
]
