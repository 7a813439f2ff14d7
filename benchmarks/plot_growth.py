"""Draw docs/performance_growth.png from benchmarks/results/growth.json (and atlas.json):
branch time against NTST, panel time against the number of slices, atlas memory.

Usage: python benchmarks/plot_growth.py
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RES = ROOT / "benchmarks" / "results"
OUT = ROOT / "docs" / "performance_growth.png"


def main() -> None:
    g = json.loads((RES / "growth.json").read_text())
    atlas = json.loads((RES / "atlas.json").read_text()) if (RES / "atlas.json").exists() \
        else {}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    rows = g.get("branch_vs_ntst", [])
    if rows:
        nt = np.array([r["ntst"] for r in rows], float)
        ax.plot(nt, [r["cpu_s"] for r in rows], "o-", label="branch (CPU)")
        ax.plot(nt, [r["wall_s"] for r in rows], "s--", alpha=0.6, label="branch (wall)")
        per = np.array([r["factorisation_s"] + r["evaluation_s"] + r["solve_s"]
                        for r in rows])
        ax.plot(nt, per * 1e3, "^-", label="one Newton step x 1000")
        c = np.polyfit(nt, [r["cpu_s"] for r in rows], 1)
        xx = np.linspace(0, nt.max(), 50)
        ax.plot(xx, np.polyval(c, xx), ":", color="gray",
                label=f"fit {c[1]:.2f} s + {1e3 * c[0]:.1f} ms x NTST")
        ax.set_xlabel("NTST (NCOL = 4)")
        ax.set_ylabel("s")
        ax.set_title("psi-shimmy branch of Fig. 9b (86 points)")
        ax.set_xlim(0, None)
        ax.set_ylim(0, None)
        ax.legend(fontsize=7)
    ax = axes[1]
    rows = g.get("panel_vs_slices", [])
    if rows:
        ns = [r["n_slices"] for r in rows]
        ax.plot(ns, [r["wall_s"] for r in rows], "o-", label="total")
        for stage in ("slices", "lpc_curves", "tr_curves", "regions"):
            ax.plot(ns, [r["stages_s"].get(stage, 0.0) for r in rows], ".--", label=stage)
        ax.set_xlabel("slices")
        ax.set_ylabel("s (wall, 1 process)")
        ax.set_title("one panel, mu = 0 (Fig. 10)")
        ax.set_xlim(0, None)
        ax.set_ylim(0, None)
        ax.legend(fontsize=7)
    ax = axes[2]
    runs = atlas.get("runs", {})
    if runs:
        names = list(runs)
        x = np.arange(len(names))
        ax.bar(x - 0.2, [runs[n]["peak_rss_total_mb"] for n in names], 0.4, label="all processes")
        ax.bar(x + 0.2, [runs[n]["peak_rss_one_process_mb"] for n in names], 0.4,
               label="largest process")
        ax.axhline(2048, color="red", ls=":", label="2 GB")
        ax.set_xticks(x, [f"{n}\n{runs[n]['seconds']:.0f} s" for n in names], fontsize=8)
        ax.set_ylabel("peak RSS [MB]")
        ax.set_title("8-panel atlas: peak memory and time")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT, dpi=110)
    print("wrote", OUT)


if __name__ == "__main__":
    main()
