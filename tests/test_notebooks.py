"""Every notebook (jupytext percent script) runs top to bottom as a script and saves figures:
in quick mode in the default suite, in full mode (the real grids, Dask worker processes, so a
missing ``__main__`` guard shows) in the slow tests."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import jupytext
import pytest

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.py"))
#: Notebooks whose quick mode alone takes 40-50 s on 2 cores (IPOPT co-design solves, a Pareto
#: chain and its population on Dask): their quick run is a slow test too, to keep the default
#: suite short; the studies they show are tested in the default suite by their own test files.
HEAVY = {"synthesis", "pareto"}
QUICK_RUNS = [pytest.param(p, id=p.stem, marks=pytest.mark.slow) if p.stem in HEAVY
              else pytest.param(p, id=p.stem) for p in NOTEBOOKS]


def test_there_are_notebooks():
    assert NOTEBOOKS


def run_notebook(path: Path, folder: Path, *, quick: bool, timeout: float) -> None:
    """Run ``path`` as a script in ``folder``; assert it exits 0 and saved a figure."""
    notebook = jupytext.read(path)
    assert sum(cell.cell_type == "markdown" for cell in notebook.cells) >= 1
    assert sum(cell.cell_type == "code" for cell in notebook.cells) >= 2
    env = {k: v for k, v in os.environ.items() if k != "HYBRID5_QUICK"}
    env.update({"MPLBACKEND": "Agg", "HYBRID5_FIGURES": str(folder / "figures")})
    if quick:
        env["HYBRID5_QUICK"] = "1"
    done = subprocess.run([sys.executable, str(path)], cwd=folder, env=env, capture_output=True,
                          text=True, timeout=timeout, check=False)
    assert done.returncode == 0, done.stderr[-4000:]
    assert list((folder / "figures").glob("*.png")), "the notebook saved no figure"


@pytest.mark.parametrize("path", QUICK_RUNS)
def test_notebook_runs_in_quick_mode(path, tmp_path):
    run_notebook(path, tmp_path, quick=True, timeout=600)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_in_full_mode(path, tmp_path):
    run_notebook(path, tmp_path, quick=False, timeout=3600)
