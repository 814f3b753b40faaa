"""The paper's geometry figures (f:bc, f:quasi) are reproduced by scripts."""
import runpy
import sys
from pathlib import Path

import pytest


@pytest.mark.parametrize("name", ["fig_bc", "fig_quasi"])
def test_figure_script_writes_png(tmp_path, monkeypatch, name):
    out = tmp_path / f"{name}.png"
    monkeypatch.setattr(sys, "argv", [name, "--out", str(out)])
    runpy.run_path(str(Path(__file__).parent.parent / "scripts" / f"{name}.py"), run_name="__main__")
    assert out.read_bytes()[:4] == b"\x89PNG" and out.stat().st_size > 10000
