"""Every quantitative statement of Howcroft et al. (2013) that the project reproduces, as data.

One :class:`PaperNumber` per statement: the value as printed, the precision it is printed with,
where it is (section, figure) and how it is given - stated in the text, or only shown in a
figure (the text rendering of the paper has no figures, so no value is read off one: such
entries have ``value=None`` and the project's number stands alone). Qualitative statements that
the tables check beside the numbers (a shimmy type, a count, a sequence) are entries with a
string or integer value.

The table is the single source of the paper's column in docs/validation.md; the computations
that give the project's column are in :mod:`analyses.validation`. Table 1 (the model's
inputs, not results) is checked field by field in ``tests/test_parameters.py``.

Relations
---------
``"="``
    the number is stated; it agrees if the project's value rounds to it at ``resolution``.
``"~"``
    stated as approximate ("about", "~", "near"); same test, read with its qualifier.
``"nearly"``
    "nearly X": a value a little below X (no tolerance is stated).
``"<"``
    an upper bound ("submillimeter": below 1 mm).
``"is"``
    a qualitative statement or a count; agrees if equal.
``"figure"``
    shown only in a figure; no value to compare.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PaperNumber", "PAPER_NUMBERS", "paper_number", "RELATIONS"]

#: The allowed values of :attr:`PaperNumber.relation`.
RELATIONS = ("=", "~", "nearly", "<", "is", "figure")


@dataclass(frozen=True)
class PaperNumber:
    """One statement of the paper.

    Attributes
    ----------
    key : str
        Stable identifier, e.g. ``'fig13.tristable.right'`` (cite it with the tables).
    quantity : str
        What is stated, in words (units in ``unit``).
    printed : str
        The statement as printed, e.g. ``'44.2'``, ``'~10.6'``, ``'nearly 10'``.
    value : float, int, str or None
        The number (or the qualitative value) the statement gives; None if only a figure
        shows it.
    resolution : float or None
        The unit of the last printed digit of ``value`` (0.1 for ``'44.2'``), in ``unit``.
    unit : str
        Unit of ``value`` ('' for counts and qualitative values).
    relation : str
        How the project's number is compared (see the module docstring).
    location : str
        Section of the paper, e.g. ``'4.3'``.
    figure : str
        Figure or table it belongs to (``''`` if none).
    source : str
        ``'text'`` (stated in the text) or ``'figure'`` (shown only in a figure).
    """

    key: str
    quantity: str
    printed: str
    value: float | int | str | None
    resolution: float | None
    unit: str
    relation: str
    location: str
    figure: str
    source: str

    def __post_init__(self) -> None:
        if self.relation not in RELATIONS:
            raise ValueError(f"{self.key}: relation {self.relation!r} not in {RELATIONS}")
        if self.source not in ("text", "figure"):
            raise ValueError(f"{self.key}: source {self.source!r} must be 'text' or 'figure'")
        if (self.value is None) != (self.relation == "figure"):
            raise ValueError(f"{self.key}: value None exactly for relation 'figure'")

    @property
    def where(self) -> str:
        """``'section 4.3, Fig. 13, text'``: where to find the statement."""
        parts = [f"section {self.location}"] + ([self.figure] if self.figure else [])
        return ", ".join(parts + [self.source])


def _n(key: str, quantity: str, printed: str, value: float | int | str | None,
       resolution: float | None, unit: str, relation: str, location: str, figure: str = "",
       source: str = "text") -> PaperNumber:
    return PaperNumber(key, quantity, printed, value, resolution, unit, relation, location,
                       figure, source)


#: The paper's statements, in the order of the paper.
PAPER_NUMBERS: tuple[PaperNumber, ...] = (
    # section 2.3: the parameters give "linear frequencies of 9.81 Hz, 16.05 Hz, and 13.63 Hz"
    _n("linear.psi", "uncoupled linear frequency of psi", "9.81", 9.81, 0.01, "Hz", "=", "2.3"),
    _n("linear.delta", "uncoupled linear frequency of delta", "16.05", 16.05, 0.01, "Hz", "=",
       "2.3"),
    _n("linear.beta", "uncoupled linear frequency of beta", "13.63", 13.63, 0.01, "Hz", "=",
       "2.3"),
    # section 3.1 repeats two of them with one decimal
    _n("linear.psi.3.1", "linear torsional frequency (quoted with Fig. 7)", "9.8", 9.8, 0.1, "Hz",
       "=", "3.1", "Fig. 7"),
    _n("linear.delta.3.1", "linear frequency of delta (quoted with Fig. 8)", "16.1", 16.1, 0.1,
       "Hz", "=", "3.1", "Fig. 8"),
    # Fig. 7: mu = 0, V = 40 m/s, Fz = 2e5 N
    _n("fig7.type", "shimmy type", "torsional psi-shimmy", "psi", None, "", "is", "3.1",
       "Fig. 7"),
    _n("fig7.psi_amplitude", "psi amplitude", "nearly 10", 10.0, 1.0, "deg", "nearly", "3.1",
       "Fig. 7"),
    _n("fig7.freq_psi", "frequency of psi", "~10.6", 10.6, 0.1, "Hz", "~", "3.1", "Fig. 7"),
    _n("fig7.freq_delta", "frequency of delta (locked to psi)", "~10.6", 10.6, 0.1, "Hz", "~",
       "3.1", "Fig. 7"),
    _n("fig7.freq_orbit", "frequency of the periodic orbit", "~10.6", 10.6, 0.1, "Hz", "~", "3.1",
       "Fig. 7"),
    _n("fig7.beta_ratio", "frequency of beta / frequency of psi", "twice", 2, 1, "", "=", "3.1",
       "Fig. 7"),
    _n("fig7.freq_lambda", "frequency of lambda / frequency of psi", "the frequency of psi", 1,
       1, "", "=", "3.1", "Fig. 7"),
    _n("fig7.phase_lambda", "phase of lambda relative to psi", "in phase", 0.0, None, "deg", "~",
       "3.1", "Fig. 7"),
    _n("fig7.delta_tilde", "delta~ amplitude", "submillimeter", 1.0, None, "mm", "<", "3.1",
       "Fig. 7"),
    _n("fig7.beta_tilde", "beta~ amplitude", "submillimeter", 1.0, None, "mm", "<", "3.1",
       "Fig. 7"),
    # Fig. 8: mu = 0, V = 100 m/s, Fz = 4e5 N
    _n("fig8.type", "shimmy type", "in-plane delta-shimmy", "delta", None, "", "is", "3.1",
       "Fig. 8"),
    _n("fig8.freq", "frequency of delta", "about 15.5", 15.5, 0.1, "Hz", "~", "3.1", "Fig. 8"),
    _n("fig8.phase_lambda", "phase shift of lambda relative to delta~ (magnitude)", "pi/2", 90.0,
       None, "deg", "~", "3.1", "Fig. 8"),
    # Fig. 9: one-parameter diagrams at mu = 0
    _n("fig9a.n_hopf", "Fz = 2e5 N: Hopf points of straight rolling", "two", 2, 1, "", "is",
       "3.2", "Fig. 9(a)"),
    _n("fig9a.kinds", "Fz = 2e5 N: criticality of the Hopf points", "supercritical",
       "supercritical", None, "", "is", "3.2", "Fig. 9(a)"),
    _n("fig9a.hopf1", "Fz = 2e5 N: lower Hopf point", "(figure)", None, None, "m/s", "figure",
       "3.2", "Fig. 9(a)", "figure"),
    _n("fig9a.hopf2", "Fz = 2e5 N: upper Hopf point", "(figure)", None, None, "m/s", "figure",
       "3.2", "Fig. 9(a)", "figure"),
    _n("fig9b.delta_pair", "Fz = 4e5 N: a second Hopf pair, of delta-shimmy",
       "second pair (delta)", "delta", None, "", "is", "3.2", "Fig. 9(b)"),
    _n("fig9b.delta_hopf1", "Fz = 4e5 N: lower Hopf point of the delta pair", "(figure)", None,
       None, "m/s", "figure", "3.2", "Fig. 9(b)", "figure"),
    _n("fig9b.delta_hopf2", "Fz = 4e5 N: upper Hopf point of the delta pair", "(figure)", None,
       None, "m/s", "figure", "3.2", "Fig. 9(b)", "figure"),
    _n("fig9b.bistable.left", "Fz = 4e5 N: bistable interval, left end (torus point)", "19.5",
       19.5, 0.1, "m/s", "=", "3.2", "Fig. 9(b)"),
    _n("fig9b.bistable.right", "Fz = 4e5 N: bistable interval, right end (torus point)",
       "205.7", 205.7, 0.1, "m/s", "=", "3.2", "Fig. 9(b)"),
    # Fig. 10: two-parameter diagram at mu = 0
    _n("fig10.n_hh", "mu = 0: double Hopf points (HH)", "a pair", 2, 1, "", "is", "3.3",
       "Fig. 10"),
    _n("fig10.n_dh", "mu = 0: degenerate Hopf points (DH)", "two", 2, 1, "", "is", "3.3",
       "Fig. 10"),
    _n("fig10.hh_low.V", "mu = 0: low-speed HH point, V", "(figure)", None, None, "m/s",
       "figure", "3.3", "Fig. 10", "figure"),
    _n("fig10.hh_low.Fz", "mu = 0: low-speed HH point, Fz", "(figure)", None, None, "N",
       "figure", "3.3", "Fig. 10", "figure"),
    _n("fig10.hh_high.V", "mu = 0: high-speed HH point, V", "(figure)", None, None, "m/s",
       "figure", "3.3", "Fig. 10", "figure"),
    _n("fig10.hh_high.Fz", "mu = 0: high-speed HH point, Fz", "(figure)", None, None, "N",
       "figure", "3.3", "Fig. 10", "figure"),
    _n("fig10.dh_low.V", "mu = 0: low-speed DH point, V", "(figure)", None, None, "m/s",
       "figure", "3.3", "Fig. 10", "figure"),
    _n("fig10.dh_low.Fz", "mu = 0: low-speed DH point, Fz", "(figure)", None, None, "N",
       "figure", "3.3", "Fig. 10", "figure"),
    _n("fig10.dh_high.V", "mu = 0: high-speed DH point, V", "(figure)", None, None, "m/s",
       "figure", "3.3", "Fig. 10", "figure"),
    _n("fig10.dh_high.Fz", "mu = 0: high-speed DH point, Fz", "(figure)", None, None, "N",
       "figure", "3.3", "Fig. 10", "figure"),
    # Fig. 11: Hopf curves for several mu
    _n("fig11.mu7.hh.V", "mu = 7 deg: double Hopf point of the new loop, V", "V ~ 145", 145.0,
       1.0, "m/s", "~", "4.1", "Fig. 11(b)"),
    _n("fig11.mu7.hh.Fz", "mu = 7 deg: double Hopf point of the new loop, Fz", "(figure)", None,
       None, "N", "figure", "4.1", "Fig. 11(b)", "figure"),
    _n("fig11.mu7.hh.family", "mu = 7 deg: the loop's section at the HH point oscillates near the "
       "linear frequency of", "beta (green)", "beta", None, "", "is", "4.1", "Fig. 11(b)"),
    _n("fig11.mu7.hh.freq_beta", "mu = 7 deg: frequency of that (beta-family) pair at the HH "
       "point", "(colour: near 13.63)", None, None, "Hz", "figure", "4.1", "Fig. 11(b)",
       "figure"),
    # saddle transitions: a change of connectivity of the Hopf curves between two values of mu,
    # near a point of (V, Fz) the text gives approximately
    _n("fig11.saddle1", "saddle transition of the Hopf curves between mu = 20 and 22 deg near "
       "(V, Fz) = (7 m/s, 5.1e5 N)", "yes, near (7, 5.1e5)", "yes", None, "", "is", "4.1",
       "Fig. 11(c)-(d)"),
    _n("fig11.saddle2", "saddle transition of the Hopf curves between mu = 22 and 24 deg near "
       "(V, Fz) = (9 m/s, 2.6e5 N)", "yes, near (9, 2.6e5)", "yes", None, "", "is", "4.1",
       "Fig. 11(d)-(e)"),
    # Figs. 13-14: mu = 24 deg, Fz = 5e5 N
    _n("fig13.tristable.left", "tristable interval, left end (torus point of delta-shimmy)",
       "14.6", 14.6, 0.1, "m/s", "=", "4.3", "Fig. 13"),
    _n("fig13.tristable.right", "tristable interval, right end (fold of psi-shimmy)", "44.2",
       44.2, 0.1, "m/s", "=", "4.3", "Fig. 13"),
    _n("fig13.isola.left", "psi-shimmy isola, lower fold", "(figure)", None, None, "m/s",
       "figure", "4.3", "Fig. 13", "figure"),
    _n("fig13.isola.folds", "folds bounding the psi-shimmy loop (not connected to straight "
       "rolling)", "two", 2, 1, "", "is", "4.3", "Fig. 13"),
    _n("fig14.sequence", "shimmy type before each impulse and at the end (V = 30 m/s; 10 kN m s "
       "on delta at 20 s, 4 kN m s on beta at 40 s, each over 0.05 s)", "psi -> delta -> beta",
       "psi -> delta -> beta", None, "", "is", "4.3", "Fig. 14"),
    _n("fig14.freq1", "dominant frequency over 15-20 s", "(figure)", None, None, "Hz", "figure",
       "4.3", "Fig. 14", "figure"),
    _n("fig14.freq2", "dominant frequency over 35-40 s", "(figure)", None, None, "Hz", "figure",
       "4.3", "Fig. 14", "figure"),
    _n("fig14.freq3", "dominant frequency over 55-60 s", "(figure)", None, None, "Hz", "figure",
       "4.3", "Fig. 14", "figure"),
)

_BY_KEY = {p.key: p for p in PAPER_NUMBERS}
if len(_BY_KEY) != len(PAPER_NUMBERS):  # pragma: no cover - a data error
    raise ValueError("duplicate keys in PAPER_NUMBERS")


def paper_number(key: str) -> PaperNumber:
    """The entry with ``key`` (KeyError naming the known keys otherwise)."""
    try:
        return _BY_KEY[key]
    except KeyError:
        raise KeyError(f"no paper number {key!r}; known: {sorted(_BY_KEY)}") from None
