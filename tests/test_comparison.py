"""Cross-validation of the reduced model against the multibody model, and the report."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from comparison import CONFIGURATIONS, ReportSettings, run_report
from comparison.configs import REFERENCE
from comparison.cycles import PAPER_SAMPLES, compare_cycle, reduced_orbit
from comparison.hopf import compare_hopf
from comparison.linear import compare_linear
from multibody import MultibodyBackend
from reduced_model import Parameters


@pytest.fixture(scope="module")
def matched() -> MultibodyBackend:
    return MultibodyBackend(mass="matched", gyroscopic=False)


def test_linear_modes_agree_at_mu0(matched) -> None:
    metrics, pairs = compare_linear(Parameters(mu=0.0), (20.0, 150.0), (2e5, 5e5), REFERENCE,
                                    matched)
    assert len(pairs) == 12                              # 3 oscillatory modes x 4 points
    assert all(m.passed for m in metrics)
    assert max(p.freq_rel_diff for p in pairs) < 1e-6   # same equations, FD linearisation
    assert max(p.growth_diff for p in pairs) < 1e-5


def test_hopf_points_agree_at_mu0_and_gyro_moves_them(matched) -> None:
    m, pairs = compare_hopf(Parameters(mu=0.0), 2e5, REFERENCE, matched)
    assert len(pairs) == 2 and all(x.passed for x in m)
    assert pairs[0].v_reduced == pytest.approx(4.4775, abs=1e-3)
    assert abs(pairs[0].v_multibody - pairs[0].v_reduced) < 1e-4
    gyro = [c for c in CONFIGURATIONS if c.name == "matched+gyro"][0]
    mg, pg = compare_hopf(Parameters(mu=0.0), 2e5, gyro,
                          MultibodyBackend(mass="matched", gyroscopic=True))
    assert all(x.passed is None and x.tolerance is None for x in mg)   # a sensitivity
    shift = [abs(p.v_multibody - p.v_reduced) / p.v_reduced for p in pg]
    assert max(shift) > 1e-2                 # spinning wheels move the psi-shimmy Hopf points


def test_fig7_cycle_agrees(matched) -> None:
    orbit = reduced_orbit(PAPER_SAMPLES[0])
    assert orbit.shimmy_type == "psi"
    assert orbit.psi_amp_deg == pytest.approx(8.9798, abs=1e-3)
    metrics, run = compare_cycle(orbit, REFERENCE, matched, t_end=8.0)
    byname = {m.name.split("/")[-1]: m for m in metrics}
    assert all(m.passed for m in metrics)
    assert byname["psi_amplitude"].difference < 2e-3
    assert byname["frequency"].difference < 1e-3


@pytest.mark.slow
def test_report_files_and_browser(tmp_path) -> None:
    settings = ReportSettings(mu_list=(0.0,), V_grid=(40.0, 150.0), Fz_grid=(2e5, 4e5),
                              hopf_fz=(2e5,), samples=PAPER_SAMPLES[:1], cycle_t_end=6.0)
    res = run_report(tmp_path, settings, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["passed"] is True and summary["passed"] == res.passed
    assert summary["metrics"] and all(
        {"name", "reduced", "multibody", "tolerance", "passed"} <= set(m)
        for m in summary["metrics"])
    checked = [m for m in summary["metrics"] if m["passed"] is not None]
    assert len(checked) > 10
    for f in summary["figures"]:
        assert (tmp_path / f).stat().st_size > 5000
    md = (tmp_path / "report.md").read_text()
    assert "PASSED" in md and "| metric |" in md
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("Debian's chromium is not installed (README's test command installs it)")
    out = subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={tmp_path / 'chrome'}",
         "--virtual-time-budget=10000", "--dump-dom", (tmp_path / "report.html").as_uri()],
        capture_output=True, text=True, timeout=120)
    n = len(summary["figures"])
    assert f"figures-loaded:{n}/{n}" in out.stdout, out.stdout[-500:]
