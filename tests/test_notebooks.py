"""Every notebook (jupytext percent script) runs top to bottom in quick mode and saves figures."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import jupytext
import pytest

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.py"))


def test_there_are_notebooks():
    assert NOTEBOOKS


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_in_quick_mode(path, tmp_path):
    notebook = jupytext.read(path)
    assert sum(cell.cell_type == "markdown" for cell in notebook.cells) >= 1
    assert sum(cell.cell_type == "code" for cell in notebook.cells) >= 2
    env = {**os.environ, "HYBRID5_QUICK": "1", "MPLBACKEND": "Agg",
           "HYBRID5_FIGURES": str(tmp_path / "figures")}
    done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-4000:]
    assert list((tmp_path / "figures").glob("*.png")), "the notebook saved no figure"
