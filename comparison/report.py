"""The cross-validation report: both models on the same parameters, every difference with its
tolerance, written as a self-contained HTML page, a Markdown page and ``summary.json``."""

from __future__ import annotations

import base64
import html
import io
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from reduced_model import Parameters
from reduced_model.diagram2d import two_parameter_diagram
from reduced_model.io import atomic_write_bytes, atomic_write_text, to_jsonable
from reduced_model.plotting import save_figure

from .configs import CONFIGURATIONS, Configuration
from .cycles import PAPER_SAMPLES, CycleSample, compare_cycle, reduced_orbit
from .figures import (hopf_curve_figure, hopf_deviation_figure, linear_deviation_figure,
                      overlay_figure)
from .hopf import compare_hopf
from .linear import compare_linear
from .metrics import ComparisonResult, Metric, TOLERANCES

__all__ = ["ReportSettings", "run_report"]


@dataclass(frozen=True)
class ReportSettings:
    """What the report compares.

    Attributes
    ----------
    mu_list : tuple of float
        Side-stay angles [deg].
    V_grid, Fz_grid : tuple of float
        Operating points of the linear comparison [m/s], [N].
    hopf_fz : tuple of float
        Fz slices [N] of the Hopf comparison (for every mu).
    samples : tuple of CycleSample
        Limit-cycle samples (those whose mu is in ``mu_list`` are used).
    configurations : tuple of Configuration
        Multibody configurations.
    cycle_t_end : float
        Multibody simulation time of a cycle sample [s].
    hopf_curves : bool
        Draw the reduced model's Hopf curves under the Hopf points.
    """

    mu_list: tuple[float, ...] = (0.0, 24.0)
    V_grid: tuple[float, ...] = (10.0, 40.0, 100.0, 250.0)
    Fz_grid: tuple[float, ...] = (1e5, 3e5, 5e5)
    hopf_fz: tuple[float, ...] = (2e5, 4e5, 5e5)
    samples: tuple[CycleSample, ...] = PAPER_SAMPLES
    configurations: tuple[Configuration, ...] = CONFIGURATIONS
    cycle_t_end: float = 12.0
    hopf_curves: bool = True


def _fig_bytes(fig) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


@dataclass
class _Figures:
    out: Path
    items: list[tuple[str, str, bytes]] = field(default_factory=list)  # (file, caption, png)

    def add(self, fig, name: str, caption: str) -> None:
        data = _fig_bytes(fig)
        atomic_write_bytes(self.out / name, data)
        self.items.append((name, caption, data))


def run_report(out_dir: str | Path = "report", settings: ReportSettings | None = None, *,
               progress: bool = True) -> ComparisonResult:
    """Run the comparison and write ``report.html``, ``report.md``, ``summary.json`` and the
    figures into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output directory (created).
    settings : ReportSettings, optional
        What to compare (defaults: mu = 0 and 24 deg, the paper's shimmy examples).
    progress : bool
        Show a progress bar over the stages.
    """
    from multibody import MultibodyBackend

    settings = settings or ReportSettings()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = _Figures(out)
    backends = {c.name: MultibodyBackend(mass=c.mass, gyroscopic=c.gyroscopic)
                for c in settings.configurations}
    samples = [s for s in settings.samples if s.mu in settings.mu_list]
    n_stages = len(settings.mu_list) * (2 + int(settings.hopf_curves)) + len(samples) + 2
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=n_stages, desc="cross-validation report", unit="stage")

    def tick(label: str) -> None:
        if bar is not None:
            bar.set_postfix_str(label)
            bar.update(1)

    metrics: list[Metric] = []
    mode_pairs = []
    hopf_pairs = []
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    try:
        for mu in settings.mu_list:
            params = Parameters(mu=mu)
            t0 = time.perf_counter()
            for cfg in settings.configurations:
                m, pairs = compare_linear(params, settings.V_grid, settings.Fz_grid, cfg,
                                          backends[cfg.name])
                metrics += m
                mode_pairs += pairs
            timings[f"linear mu={mu:g}"] = time.perf_counter() - t0
            tick(f"linear mu={mu:g}")
            t0 = time.perf_counter()
            for Fz in settings.hopf_fz:
                for cfg in settings.configurations:
                    m, pairs = compare_hopf(params, Fz, cfg, backends[cfg.name])
                    metrics += m
                    hopf_pairs += pairs
            timings[f"hopf mu={mu:g}"] = time.perf_counter() - t0
            tick(f"hopf mu={mu:g}")
            if settings.hopf_curves:
                t0 = time.perf_counter()
                d = two_parameter_diagram(params, cycles=False, n_slices=16, workers=1)
                figs.add(hopf_curve_figure(d.hopf_curves, hopf_pairs, mu),
                         f"hopf_points_mu{mu:g}.png",
                         f"Hopf points of straight rolling at the Fz slices, mu = {mu:g} deg: "
                         "reduced model (circles) and the multibody configurations, on the "
                         "reduced model's Hopf curves (grey).")
                timings[f"hopf curves mu={mu:g}"] = time.perf_counter() - t0
                tick(f"Hopf curves mu={mu:g}")
        for s in samples:
            t0 = time.perf_counter()
            orbit = reduced_orbit(s)
            runs, labels = [], []
            for cfg in settings.configurations:
                m, run = compare_cycle(orbit, cfg, backends[cfg.name], settings.cycle_t_end)
                metrics += m
                runs.append(run)
                labels.append(f"multibody {cfg.name}")
            figs.add(overlay_figure(orbit.run, runs, labels,
                                    f"{s.name}: mu = {s.mu:g} deg, V = {s.V:g} m/s, Fz = "
                                    f"{s.Fz:g} N ({orbit.shimmy_type}-shimmy in the reduced "
                                    "model)"),
                     f"overlay_{_slug(s.name)}.png",
                     f"{s.name}: steady oscillation of the reduced model and of the multibody "
                     "configurations started on the reduced orbit (last 0.6 s, spectra of the "
                     "last 4 s).")
            timings[f"cycle {s.name}"] = time.perf_counter() - t0
            tick(s.name)
        figs.add(linear_deviation_figure(mode_pairs), "linear_deviation.png",
                 "Differences of the eigenvalues of straight rolling on the (V, Fz) grid, every "
                 "mode and configuration.")
        figs.add(hopf_deviation_figure(hopf_pairs), "hopf_deviation.png",
                 "Relative difference of every Hopf velocity, by configuration.")
        tick("figures")
    finally:
        if bar is not None:
            bar.close()
    timings["total"] = time.perf_counter() - t_all
    result = ComparisonResult(
        metrics=tuple(metrics),
        settings={"mu_list": list(settings.mu_list), "V_grid": list(settings.V_grid),
                  "Fz_grid": list(settings.Fz_grid), "hopf_fz": list(settings.hopf_fz),
                  "samples": [to_jsonable(s) for s in samples],
                  "configurations": [to_jsonable(c) for c in settings.configurations],
                  "tolerances": {f"{q}/{'mu=0' if z else 'mu!=0'}": v
                                 for (q, z), v in TOLERANCES.items()}},
        timings=timings, figures=tuple(f for f, _, _ in figs.items))
    atomic_write_text(out / "summary.json", json.dumps(result.summary(), indent=2))
    atomic_write_text(out / "report.md", _markdown(result, figs))
    atomic_write_text(out / "report.html", _html(result, figs))
    tick("written")
    return result


def _slug(s: str) -> str:
    import re
    return re.sub(r"_+", "_", "".join(c if c.isalnum() else "_" for c in s.lower())).strip("_")


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "n/a"
    return f"{x:.6g}"


_INTRO = (
    "Both models run on the same parameters (Table 1 of Howcroft et al. 2013, side-stay "
    "angle mu as listed). The reference multibody configuration has the reduced model's "
    "assumptions - inertias matched to I_psi, I_delta, I_beta and no gyroscopic effect - so "
    "its differences measure how faithfully the rigid-body model and the reduced equations "
    "describe the same gear; they carry tolerances. The other configurations (physical "
    "masses, spinning wheels) show what each assumption of the paper moves; they are "
    "sensitivities, reported without a verdict.")

_EXPLAIN = (
    "At mu = 0 the two models agree to the accuracy of the numerics (finite-difference "
    "linearisation, Hopf root finding, fixed-step RK4 of the multibody model). At mu != 0 the "
    "paper's equations (2.1)-(2.9) treat the twist psi + beta sin p and the generalised force "
    "(2.9) consistently only to first order in delta, while the rigid-body model is exact; "
    "straight rolling at mu = 24 deg sits at delta of 1e-3 to 3e-3 rad, which moves Hopf "
    "velocities by up to a few per cent (docs/validation.md). The tolerances for mu != 0 state "
    "that bound; a failure there means the difference exceeds it.")


def _rows(metrics: list[Metric]) -> list[list[str]]:
    return [[m.name, m.configuration, _fmt(m.reduced), _fmt(m.multibody), m.unit,
             _fmt(m.difference), _fmt(m.tolerance),
             "-" if m.passed is None else ("pass" if m.passed else "FAIL"), m.note]
            for m in metrics]


_HEAD = ["metric", "configuration", "reduced", "multibody", "unit", "difference", "tolerance",
         "verdict", "note"]


def _markdown(res: ComparisonResult, figs: _Figures) -> str:
    lines = ["# Cross-validation: reduced model against multibody model", "",
             f"**Verdict: {'PASSED' if res.passed else 'FAILED'}** - {len(res.checked)} "
             f"checked metrics, {len(res.failures())} outside tolerance; "
             f"{len(res.metrics) - len(res.checked)} sensitivities. Run time "
             f"{res.timings.get('total', 0):.0f} s.", "", _INTRO, "", _EXPLAIN, ""]
    for title, sel in (("Checked metrics (matched masses, no gyroscopic effect)", res.checked),
                       ("Sensitivities (other configurations)",
                        [m for m in res.metrics if m.passed is None])):
        lines += [f"## {title}", "", "| " + " | ".join(_HEAD) + " |",
                  "|" + "---|" * len(_HEAD)]
        lines += ["| " + " | ".join(r) + " |" for r in _rows(sel)]
        lines.append("")
    lines += ["## Figures", ""]
    for name, cap, _ in figs.items:
        lines += [f"![{cap}]({name})", "", f"*{cap}*", ""]
    return "\n".join(lines)


def _html(res: ComparisonResult, figs: _Figures) -> str:
    def table(sel: list[Metric]) -> str:
        head = "".join(f"<th>{html.escape(h)}</th>" for h in _HEAD)
        body = []
        for r, m in zip(_rows(sel), sel):
            cls = "" if m.passed is None else ("pass" if m.passed else "fail")
            body.append(f"<tr class='{cls}'>" + "".join(f"<td>{html.escape(c)}</td>" for c in r)
                        + "</tr>")
        return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"

    fig_html = "".join(
        f"<figure><img class='fig' alt='{html.escape(cap)}' "
        f"src='data:image/png;base64,{base64.b64encode(data).decode()}'>"
        f"<figcaption>{html.escape(cap)}</figcaption></figure>" for name, cap, data in figs.items)
    verdict = "PASSED" if res.passed else "FAILED"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>mlg-shimmy cross-validation report</title>
<style>
body {{ font-family: sans-serif; margin: 2em; max-width: 1400px; }}
table {{ border-collapse: collapse; font-size: 12px; margin-bottom: 2em; }}
td, th {{ border: 1px solid #ccc; padding: 2px 6px; }}
tr.pass td:nth-child(8) {{ color: #1a7f37; font-weight: bold; }}
tr.fail td {{ background: #ffe5e5; }}
figure {{ margin: 1em 0 2em 0; }} img.fig {{ max-width: 100%; }}
.verdict {{ font-size: 1.3em; font-weight: bold; color: {'#1a7f37' if res.passed else '#c00'}; }}
</style></head><body>
<h1>Cross-validation: reduced model against multibody model</h1>
<p class="verdict">{verdict}: {len(res.checked)} checked metrics, {len(res.failures())} outside
tolerance; {len(res.metrics) - len(res.checked)} sensitivities.
Run time {res.timings.get('total', 0):.0f} s.</p>
<p>{html.escape(_INTRO)}</p><p>{html.escape(_EXPLAIN)}</p>
<div id="figure-check">figures not checked</div>
<h2>Checked metrics (matched masses, no gyroscopic effect)</h2>{table(res.checked)}
<h2>Sensitivities (other configurations)</h2>
{table([m for m in res.metrics if m.passed is None])}
<h2>Figures</h2>{fig_html}
<script>
window.addEventListener('load', function () {{
  var imgs = document.querySelectorAll('img.fig'), ok = 0;
  imgs.forEach(function (i) {{ if (i.complete && i.naturalWidth > 0) ok++; }});
  document.getElementById('figure-check').textContent =
      'figures-loaded:' + ok + '/' + imgs.length;
}});
</script>
</body></html>
"""
