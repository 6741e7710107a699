"""The resumable Dask sweep runner: results, chunk files, interruption and resume, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from hybrid5.kinematics import InvalidInputError
from hybrid5.studies import sweep


def square_chunk(spec):
    """A pure chunk function: values of a seeded random draw and their squares."""
    values = np.random.default_rng(spec).normal(size=7)
    return {"value": values, "square": values**2, "seed": np.array(spec)}


SPECS = list(range(10))


@pytest.fixture(scope="module")
def client():
    with sweep.dask_client(n_workers=2, processes=False) as c:
        yield c


def _loaded(workdir, n=None):
    return sweep.load_chunks(workdir, len(SPECS) if n is None else n)


def test_results_and_files(client, tmp_path):
    stamp = sweep.fingerprint("squares", SPECS)
    report = sweep.run_sweep(square_chunk, SPECS, tmp_path, stamp=stamp, client=client,
                             progress=False)
    assert sorted(report.computed) == SPECS
    assert report.reused == ()
    assert json.loads((tmp_path / sweep.MANIFEST).read_text()) == {"fingerprint": stamp,
                                                                    "n_chunks": len(SPECS)}
    chunks = _loaded(tmp_path)
    for spec, chunk in zip(SPECS, chunks, strict=True):
        expected = square_chunk(spec)
        assert int(chunk["seed"]) == spec
        np.testing.assert_array_equal(chunk["value"], expected["value"])
        np.testing.assert_array_equal(chunk["square"], expected["square"])
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file left behind


def test_run_and_load_in_a_temporary_folder_or_a_kept_one(client, tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where the temporary folder goes
    stamp = sweep.fingerprint("squares", SPECS)
    report, chunks = sweep.run_and_load(square_chunk, SPECS, None, stamp=stamp, client=client,
                                        progress=False)
    assert sorted(report.computed) == SPECS
    assert [int(c["seed"]) for c in chunks] == SPECS
    assert list(tmp_path.iterdir()) == []  # the temporary folder is gone
    kept = tmp_path / "kept"
    sweep.run_and_load(square_chunk, SPECS, kept, stamp=stamp, client=client, progress=False)
    again, chunks_again = sweep.run_and_load(square_chunk, SPECS, kept, stamp=stamp,
                                             client=client, progress=False)
    assert again.computed == ()  # resumed from the kept folder: nothing recomputed
    for a, b in zip(chunks, chunks_again, strict=True):
        np.testing.assert_array_equal(a["square"], b["square"])


def test_interrupted_run_resumes_without_recomputing(client, tmp_path):
    stamp = sweep.fingerprint("squares", SPECS)
    reference = tmp_path / "reference"
    sweep.run_sweep(square_chunk, SPECS, reference, stamp=stamp, client=client, progress=False)

    work = tmp_path / "work"
    saved = []

    def stop_after_three(index):
        saved.append(index)
        if len(saved) == 3:
            raise KeyboardInterrupt("killed after 3 chunks")

    with pytest.raises(KeyboardInterrupt, match="after 3 chunks"):
        sweep.run_sweep(square_chunk, SPECS, work, stamp=stamp, client=client, progress=False,
                        on_saved=stop_after_three)
    on_disk = sorted(int(p.stem.split("-")[1]) for p in work.glob("chunk-*.npz"))
    assert on_disk == sorted(saved)  # exactly the saved chunks are there, nothing partial
    report = sweep.run_sweep(square_chunk, SPECS, work, stamp=stamp, client=client,
                             progress=False)
    assert sorted(report.reused) == sorted(saved)
    assert sorted(report.computed) == sorted(set(SPECS) - set(saved))  # nothing twice
    for a, b in zip(_loaded(work), _loaded(reference), strict=True):
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
    again = sweep.run_sweep(square_chunk, SPECS, work, stamp=stamp, client=client,
                            progress=False)
    assert again.computed == ()
    assert len(again.reused) == len(SPECS)


KILLED_SCRIPT = textwrap.dedent("""
    import sys, time
    import numpy as np
    from hybrid5.studies import sweep

    def slow_chunk(spec):
        time.sleep(0.3)
        values = np.random.default_rng(spec).normal(size=7)
        return {"value": values, "square": values**2, "seed": np.array(spec)}

    if __name__ == "__main__":
        specs = list(range(10))
        sweep.run_sweep(slow_chunk, specs, sys.argv[1], stamp=sweep.fingerprint("squares", specs),
                        n_workers=1, processes=False, progress=False)
""")


def test_killed_process_resumes(client, tmp_path):
    """A run killed by SIGKILL after a few chunks resumes with only the missing chunks."""
    script = tmp_path / "run.py"
    script.write_text(KILLED_SCRIPT)
    work = tmp_path / "work"
    proc = subprocess.Popen([sys.executable, str(script), str(work)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while len(list(work.glob("chunk-*.npz"))) < 3:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline, "the sweep made no progress"
            time.sleep(0.02)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    done = sorted(int(p.stem.split("-")[1]) for p in work.glob("chunk-*.npz"))
    assert 3 <= len(done) < len(SPECS)
    stamp = sweep.fingerprint("squares", SPECS)
    report = sweep.run_sweep(square_chunk, SPECS, work, stamp=stamp, client=client,
                             progress=False)
    assert sorted(report.reused) == done
    assert sorted(report.computed) == sorted(set(SPECS) - set(done))
    for spec, chunk in zip(SPECS, _loaded(work), strict=True):
        np.testing.assert_array_equal(chunk["value"], square_chunk(spec)["value"])


def test_foreign_work_folder_is_refused(client, tmp_path):
    sweep.run_sweep(square_chunk, SPECS[:2], tmp_path, stamp=sweep.fingerprint("a"),
                    client=client, progress=False)
    with pytest.raises(sweep.SweepError, match="holds chunks of another sweep"):
        sweep.run_sweep(square_chunk, SPECS[:2], tmp_path, stamp=sweep.fingerprint("b"),
                        client=client, progress=False)
    with pytest.raises(sweep.SweepError, match="holds chunks of another sweep"):
        sweep.run_sweep(square_chunk, SPECS[:3], tmp_path, stamp=sweep.fingerprint("a"),
                        client=client, progress=False)


def test_missing_chunk_is_named(tmp_path):
    with pytest.raises(sweep.SweepError, match="chunk 0"):
        sweep.load_chunks(tmp_path, 1)


def test_fingerprint_tracks_content():
    assert sweep.fingerprint({"a": 1, "b": [1.0, 2.0]}) == sweep.fingerprint({"b": [1.0, 2.0], "a": 1})
    assert sweep.fingerprint({"a": 1}) != sweep.fingerprint({"a": 1.0 + 1e-15})
    assert sweep.fingerprint(np.arange(3)) == sweep.fingerprint([0, 1, 2])


@pytest.mark.parametrize("address", ["", "not an address", "tcp://", "tcp://host:99999",
                                     "http//x:1"])
def test_malformed_scheduler_address(address, tmp_path):
    with pytest.raises(InvalidInputError, match="scheduler"):
        sweep.run_sweep(square_chunk, SPECS, tmp_path, stamp="x", scheduler=address,
                        progress=False)
    assert not list(tmp_path.glob("chunk-*"))


def test_unreachable_scheduler_fails_before_work(tmp_path):
    start = time.monotonic()
    with pytest.raises(sweep.SweepError, match=r"tcp://127\.0\.0\.1:9.*no Dask scheduler"), \
            sweep.dask_client("tcp://127.0.0.1:9", connect_timeout=1.0):
        pass
    assert time.monotonic() - start < 10


def test_existing_scheduler_is_used(tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, processes=False, dashboard_address=None,
                      scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"}
                      ) as cluster:
        report = sweep.run_sweep(square_chunk, SPECS[:3], tmp_path, stamp="s",
                                 scheduler=cluster.scheduler_address, progress=False)
    assert sorted(report.computed) == [0, 1, 2]


def test_bad_options(tmp_path):
    with pytest.raises(InvalidInputError, match="at least one chunk"):
        sweep.run_sweep(square_chunk, [], tmp_path, stamp="x")
    with pytest.raises(InvalidInputError, match="n_workers = 0"), sweep.dask_client(n_workers=0):
        pass


def test_workdir_is_path(tmp_path, client):
    report = sweep.run_sweep(square_chunk, SPECS[:1], str(tmp_path / "w"), stamp="s",
                             client=client, progress=False)
    assert isinstance(report.workdir, Path)
    assert report.n_chunks == 1


@pytest.mark.parametrize("options", [{"n_workers": 0}, {"n_workers": 10**6},
                                     {"scheduler": "tcp://127.0.0.1:9"}])
def test_a_sweep_that_cannot_start_leaves_no_work_folder(tmp_path, monkeypatch, options):
    monkeypatch.setattr(sweep, "CONNECT_TIMEOUT", 1.0)
    workdir = tmp_path / "map.nc.chunks"
    with pytest.raises((InvalidInputError, sweep.SweepError)):
        sweep.run_sweep(square_chunk, SPECS, workdir, stamp="s", progress=False, **options)
    assert not workdir.exists()


def failing_chunk(spec):
    raise ZeroDivisionError(spec)


def test_a_sweep_failing_before_its_first_chunk_removes_the_folder_it_made(client, tmp_path):
    workdir = tmp_path / "w"
    with pytest.raises(ZeroDivisionError):
        sweep.run_sweep(failing_chunk, SPECS[:2], workdir, stamp="s", client=client,
                        progress=False)
    assert not workdir.exists()


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty"])
def test_damaged_chunk_is_reported_and_recomputed(client, tmp_path, damage):
    stamp = sweep.fingerprint("squares", SPECS)
    sweep.run_sweep(square_chunk, SPECS, tmp_path, stamp=stamp, client=client, progress=False)
    path = sweep.chunk_path(tmp_path, 3)
    data = path.read_bytes()
    path.write_bytes({"truncate": data[: len(data) // 2], "garbage": b"\x00" * 64,
                      "empty": b""}[damage])
    with pytest.raises(sweep.SweepError, match=r"chunk-000003\.npz cannot be read"):
        _loaded(tmp_path)
    with pytest.warns(sweep.DamagedChunkWarning, match=r"chunk-000003\.npz is damaged"):
        report = sweep.run_sweep(square_chunk, SPECS, tmp_path, stamp=stamp, client=client,
                                 progress=False)
    assert report.computed == (3,)
    assert report.damaged == (3,)
    np.testing.assert_array_equal(_loaded(tmp_path)[3]["square"], square_chunk(3)["square"])
