"""The co-design NLP compiled to C: the same optimum as the uncompiled NLP, a cache key that
follows the problem and the design, broken cache entries rebuilt (:mod:`hybrid5.kinematics.compiled`,
:class:`hybrid5.optim.synthesis.CycleNLP`)."""

from __future__ import annotations

import ctypes
import shutil

import pytest

from hybrid5.kinematics import Design, compiled
from hybrid5.optim import synthesis as sy
from hybrid5.optim.synthesis import codesign

needs_cc = pytest.mark.skipif(shutil.which("cc") is None,
                              reason="no system C compiler 'cc' on PATH: nothing to compile")
WU = Design.load("wu2017")
CYLINDER = sy.PrescribedCylinder(0.3, 0.2, -0.70)


def _small(**kw) -> sy.CycleProblem:
    return sy.CycleProblem(WU, CYLINDER, centres=[(0.0, 0.0, -0.80)], n_gridpoints=10, **kw)


def test_nlp_cache_key_follows_the_problem_and_the_design(cache, monkeypatch):
    """Equal problems meet one key; another grid, another bound structure (the cap on L1 + L2
    adds a row) or another design (digest and graph) each get their own."""
    keys = []

    def record(name, key, source, **kw):
        keys.append((name, key))
        return None  # then the uncompiled NLP is built: no compiler needed here

    monkeypatch.setattr(codesign, "cached_library", record)
    other = WU.with_geometry(L3=WU.geometry.L3 + 0.01)
    problems = [_small(), _small(), _small(max_length=1.2),
                sy.CycleProblem(WU, CYLINDER, centres=[(0.0, 0.0, -0.80)], n_gridpoints=12),
                sy.CycleProblem(other, CYLINDER, centres=[(0.0, 0.0, -0.80)], n_gridpoints=10)]
    for pb in problems:
        nlp = sy.CycleNLP(pb, compiled=True)
        assert nlp.library is None
    assert [name for name, _ in keys] == ["cycle_nlp"] * 5
    digests = [key["graph"] for _, key in keys]
    assert digests[0] == digests[1]
    assert len(set(digests[1:])) == 4
    assert keys[4][1]["design"] == other.digest != keys[0][1]["design"]


def test_default_compiles_only_large_problems(cache, monkeypatch):
    seen = []
    monkeypatch.setattr(codesign, "cached_library", lambda *a, **kw: seen.append(a) or None)
    sy.CycleNLP(_small())  # 10 gridpoints: interpreted, no build
    assert not seen
    monkeypatch.setenv("HYBRID5_COMPILE", "1")
    sy.CycleNLP(_small())
    assert len(seen) == 1


def test_compile_disabled_builds_nothing(cache, monkeypatch):
    monkeypatch.setenv("HYBRID5_COMPILE", "0")
    assert compiled.cached_library("answer", {}, lambda: pytest.fail("built")) is None


@needs_cc
@pytest.mark.parametrize("damage", ["garbage", "checksum", "record"])
def test_a_broken_library_entry_is_rebuilt(cache, damage):
    builds = []

    def source():
        builds.append(1)
        return "int hybrid5_answer(void) { return 42; }\n"

    def check(path):
        if ctypes.CDLL(str(path)).hybrid5_answer() != 42:
            raise RuntimeError("wrong library")

    key = {"function": "answer", "version": 1}
    first = compiled.cached_library("answer", key, source, check=check)
    assert first is not None
    assert len(builds) == 1
    assert compiled.cached_library("answer", key, source, check=check) == first
    assert len(builds) == 1  # a valid entry is taken as it is
    record = first.with_suffix(".json")
    if damage == "garbage":  # a new file: the loaded library stays mapped as it was
        first.unlink()
        first.write_bytes(b"not a shared library")
    elif damage == "checksum":
        record.write_text(record.read_text().replace('"sha256": "', '"sha256": "0'))
    else:
        record.unlink()
    again = compiled.cached_library("answer", key, source, check=check)
    assert again == first
    assert len(builds) == 2
    assert ctypes.CDLL(str(again)).hybrid5_answer() == 42
    other = compiled.cached_library("answer", {**key, "version": 2}, source, check=check)
    assert other != first
    assert len(builds) == 3


def test_no_compiler_means_no_library(cache, monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    monkeypatch.setattr(compiled, "_warned", set())  # said once per process: say it again
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        library = compiled.cached_library("answer", {}, lambda: "")
    assert library is None


@pytest.mark.slow
@needs_cc
def test_compiled_nlp_finds_the_uncompiled_optimum(cache):
    """Same problem, same start: the compiled NLP (C from the disk cache) and the uncompiled
    one (CasADi's virtual machine, threaded map) reach the same optimum and multipliers; a
    damaged library is rebuilt, not used (two builds of ~4 MB of C: 30 s quiet, 3 min loaded)."""
    pb = _small()
    ref = sy.solve_cycle(pb, nlp=sy.CycleNLP(pb, compiled=False))
    nlp = sy.CycleNLP(pb, compiled=True)
    assert nlp.library is not None
    assert nlp.library.parent == cache
    res = sy.solve_cycle(pb, nlp=nlp)
    assert res.success
    assert ref.success
    assert abs(res.cycle_time - ref.cycle_time) <= 1e-6 * ref.cycle_time
    for name in pb.vary:
        assert abs(res.values[name] - ref.values[name]) <= 1e-6 * abs(ref.values[name])
    assert res.binding == ref.binding
    assert res.multipliers.active == ref.multipliers.active
    nlp.library.unlink()  # a new file: the loaded library stays mapped as it was
    nlp.library.write_bytes(b"damaged")
    rebuilt = sy.CycleNLP(pb, compiled=True)
    assert rebuilt.library == nlp.library
    assert rebuilt.library.stat().st_size > 1000
    assert sy.solve_cycle(pb, nlp=rebuilt).cycle_time == res.cycle_time
