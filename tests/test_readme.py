"""The README's Python snippet runs as a plain script, from any folder."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_snippet_runs_as_a_script(tmp_path: Path) -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    (snippet,) = [b for b in blocks if "Simulation(load_scenario(" in b]
    script = tmp_path / "snippet.py"
    script.write_text(snippet)
    res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("reached"), res.stdout
    assert (tmp_path / "snapshots.png").stat().st_size > 10_000
