"""The packages' dependencies point one way (docs/architecture.md):

    continuation <- gear <- reduced_model, multibody <- analyses <- comparison <- mlg_shimmy

(the two models independent of each other: what both need is in gear/ or the engine)

checked on the import statements of every module (module level and inside functions), and
the model protocol is met by both models.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: each package and the project packages it must not import
FORBIDDEN = {
    "gear": ("reduced_model", "multibody", "analyses", "comparison", "mlg_shimmy"),
    "reduced_model": ("multibody", "analyses", "comparison", "mlg_shimmy"),
    "multibody": ("reduced_model", "analyses", "comparison", "mlg_shimmy"),
    "analyses": ("comparison", "mlg_shimmy"),
    "comparison": ("mlg_shimmy",),
}


def _imports(f: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
        elif isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
    return out


def test_dependencies_point_one_way() -> None:
    bad = [f"{f.relative_to(ROOT)} imports {m}"
           for pkg, forbidden in FORBIDDEN.items() for f in sorted((ROOT / pkg).rglob("*.py"))
           for m in sorted(_imports(f) & set(forbidden))]
    assert not bad, "\n".join(bad)


def test_both_models_meet_the_protocol() -> None:
    from gear.model import GearProblem, Model
    from multibody import MultibodyModel
    from reduced_model import Parameters, ReducedModel

    p = Parameters(mu=0.0)
    for model in (ReducedModel(), MultibodyModel()):
        assert isinstance(model, Model), model.name
        prob = model.problem(p)
        assert isinstance(prob, GearProblem) and prob.param_names[:2] == ("V", "Fz")
        assert 0.0 < model.isola_t_end <= model.isola_max_t_end
    # the same straight rolling from both (matched masses: the Lagrangian variant to 1e-12);
    # at mu = 24 deg psi, delta, beta and lambda are all non-zero there
    p = Parameters(mu=24.0)
    lag = p.replace(equations="lagrangian")
    x_red = ReducedModel().straight_rolling(lag, 40.0, 2e5)
    x_mb = MultibodyModel().straight_rolling(p, 40.0, 2e5)
    assert min(abs(x_red[[0, 1, 2, 6]])) > 1e-6
    assert max(abs(x_red - x_mb)) < 1e-10 * max(abs(x_red))
