"""Tolerance analysis: Monte Carlo against first-order propagation, the spec's validation, the
chunked (Dask) run against the in-process one, and ``hybrid5 tolerance``."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from hybrid5.kinematics import InvalidInputError
from hybrid5.studies.cli import app
from hybrid5.studies.tolerance import ToleranceSpec, describe, tolerance_map

TOLERANCES = {"base_radius": 1e-3, "base_azimuth": 5.2e-3, "platform_radius": 1e-3,
              "platform_azimuth": 5.2e-3, "L1": 1e-3, "L2": 1e-3, "encoder_offset": 5.2e-3,
              "swing_centre": 1e-3, "tool_length": 1e-3}
GRID = {"x": [-0.2, 0.2, 3], "y": [-0.2, 0.2, 3], "z": [-0.95, -0.75, 2], "alpha": 0.3}


def _spec(scale=1.0, **extra):
    data = {"tolerances": {k: v * scale for k, v in TOLERANCES.items()}, "grid": GRID,
            "samples": 2000, **extra}
    return ToleranceSpec.from_dict(data)


def test_monte_carlo_agrees_with_first_order_for_small_errors(design):
    ds = tolerance_map(design, _spec(1e-3))  # 1 um, 0.3 mdeg: the model is linear there
    ok = ds["reachable"].values
    np.testing.assert_allclose(ds["p95_error"].values[ok], ds["first_order_p95"].values[ok],
                               rtol=1e-3)
    # the closed-form RMS against the sampled one (2000 draws: a few % of sampling error)
    np.testing.assert_allclose(ds["rms_error"].values[ok], ds["first_order_rms"].values[ok],
                               rtol=0.05)
    assert ds["share"].sum() == pytest.approx(1.0)
    big = tolerance_map(design, _spec(1.0))
    # errors scale with the tolerances (first order): a thousandfold
    np.testing.assert_allclose(big["p95_error"].values[ok] / ds["p95_error"].values[ok], 1e3,
                               rtol=0.02)
    assert big.attrs["claimable_accuracy_m"] > 1e-3  # mm-level uncalibrated, above the seed's 0.1
    assert "tolerance ranking" in describe(big)


def test_the_chunked_run_on_dask_equals_the_single_one(design):
    one = tolerance_map(design, _spec(samples=60, chunk_samples=60))
    chunked = tolerance_map(design, _spec(samples=60, chunk_samples=20), processes=False,
                            n_workers=1)
    for name in ("p95_error", "rms_error", "max_error", "first_order_p95", "share"):
        xr.testing.assert_equal(one[name], chunked[name])


@pytest.mark.parametrize(("change", "message"), [
    ({"tolerances": {"L7": 1e-3}}, r"unknown key\(s\) \['L7'\]"),
    ({"tolerances": {"L1": -1e-3}}, "must be >= 0"),
    ({"tolerances": {"L1": [1e-3, 1e-3]}}, "expected a number or a list of 3"),
    ({"distribution": "triangle"}, "distribution = 'triangle'"),
    ({"samples": 5}, "samples = 5: expected an integer >= 10"),
    ({"grid": {"x": [0.1, -0.1, 3]}}, "need min < max"),
    ({"bogus": 1}, r"unknown key\(s\) \['bogus'\]"),
])
def test_bad_specs_are_refused(change, message):
    data = {"tolerances": {"L1": 1e-3}, **change}
    with pytest.raises(InvalidInputError, match=message):
        ToleranceSpec.from_dict(data)


def test_tolerance_command(tmp_path):
    spec = tmp_path / "tolerances.toml"
    spec.write_text('samples = 200\n[tolerances]\nL2 = 1e-3\nencoder_offset = 0.005\n'
                    '[grid]\nx = [-0.1, 0.1, 3]\ny = [-0.1, 0.1, 3]\nz = [-0.9, -0.9, 1]\n')
    out = tmp_path / "tol.nc"
    done = CliRunner().invoke(app, ["tolerance", "--spec", str(spec), "--out", str(out),
                                    "--plots", str(tmp_path)])
    assert done.exit_code == 0, done.output
    with xr.open_dataset(out) as ds:
        assert set(ds["tolerance"].values) == {"L2", "encoder_offset"}
        assert ds.attrs["samples"] == 200
    assert (tmp_path / "tolerance_map.png").exists()
    bad = CliRunner().invoke(app, ["tolerance", "--spec", str(spec), "--out", str(tmp_path / "x" / "t.nc")])
    assert bad.exit_code == 2
