"""README's set-up commands and .ci/run must not drift apart."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _bash_blocks(text: str) -> list[str]:
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", text, flags=re.S)]


def test_ci_runs_readme_test_command() -> None:
    blocks = _bash_blocks((ROOT / "README.md").read_text())
    test_cmd = blocks[1]  # README: first block = main job, second block = tests
    assert "pytest" in test_cmd
    ci_lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()
                if ln.strip() and not ln.startswith("#")]
    assert test_cmd in ci_lines


def test_readme_main_command_first() -> None:
    blocks = _bash_blocks((ROOT / "README.md").read_text())
    assert "mlg-shimmy" in blocks[0] and "pip install" in blocks[0]
