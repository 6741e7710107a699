"""Fuzz of the command line's front door and of the design loader (hypothesis, bounded in time).

The contract under test (docs/cli.md, "Rules shared by every command"): any input ends in a
documented exit code with a message, never a traceback; a number is accepted only when it is
ASCII decimal notation, finite and within the option's plausible range; nothing is written when
the input is refused. The heavy work behind each command is replaced by a sentinel that records
what reached it, so every example costs milliseconds: an example is either refused (exit 2,
nothing written) or reaches the work with values that are all within their ranges. The larger
end-to-end fuzz, with the real work, is ``benchmarks/fuzz_cli.py``.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from hybrid5.kinematics import Design, DesignError, Robot
from hybrid5.kinematics.design import PLAUSIBLE
from hybrid5.studies.cli import app, common, report, smoothness, synthesis, workspace

BOUNDED = settings(max_examples=60, deadline=None,
                   suppress_health_check=[HealthCheck.function_scoped_fixture,
                                          HealthCheck.too_slow])
#: Fewer examples where one builds a robot and its workspace box (~0.1-0.5 s each).
COMMANDS = settings(BOUNDED, max_examples=15)

#: Texts a user or a script might pass for a number: decimal notation of any float (tiny,
#: huge, negative), integers of any size, and the hostile ones.
number_texts = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-1e4, max_value=1e4).map(lambda v: f"{v:g}"),
    st.integers(min_value=-10**40, max_value=10**40).map(str),
    st.integers(min_value=1, max_value=6000).map(lambda n: "7" * n),
    st.sampled_from(["1e308", "-1e308", "1e-300", "1e309", "nan", "-inf", "0x10", "1_000",
                     "\u0661\u0662", "\uff11", "", " ", "1e", ".", "+", "--1", "1,5", "0.5 ",
                     "\ufeff1"]),
    st.text(max_size=8),
)


class Reached(Exception):
    """Raised by the stand-in for a command's work: the front door let the input through."""


def _reach(*args, **kwargs):
    raise Reached(args, kwargs)


def attempt(function, *args):
    """``(value, None)``, or ``(None, error)`` for the project's expected input errors."""
    try:
        return function(*args), None
    except (common.CliError, DesignError) as err:
        return None, err


@pytest.fixture
def gated(monkeypatch):
    """Replace the work of every command by :func:`_reach`."""
    monkeypatch.setattr(workspace.ws, "workspace_map", _reach)
    monkeypatch.setattr(workspace.cm, "cycle_map", _reach)
    monkeypatch.setattr(smoothness.sm, "run_smoothness", _reach)
    monkeypatch.setattr(report, "run_report", _reach)
    monkeypatch.setattr("hybrid5.studies.synthesis.run_study", _reach)
    monkeypatch.setattr("hybrid5.studies.synthesis.run_cycle_study", _reach)
    monkeypatch.setattr("hybrid5.studies.cli.mintime.MinTimePlanner", _reach)
    monkeypatch.setattr("hybrid5.studies.cli.identify.Regressor", _reach)
    monkeypatch.setattr("hybrid5.studies.calibration.plan_measurements", _reach)


def invoke(argv: list[str]):
    """Run ``argv`` in a fresh folder; return the result and the files left there."""
    with tempfile.TemporaryDirectory() as tmp:
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            result = CliRunner().invoke(app, argv, catch_exceptions=True)
        finally:
            os.chdir(cwd)
        left = sorted(str(p.relative_to(tmp)) for p in Path(tmp).rglob("*"))
    return result, left


def assert_front_door(result, left) -> bool:
    """Refused cleanly (exit 2 with a message, nothing written) or reached the work; which."""
    if isinstance(result.exception, Reached):
        return True
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(f"traceback: {result.exception!r}\n{result.output}")
    assert result.exit_code in (0, 2, 3), result.output
    if result.exit_code == 2:
        assert result.output.strip(), "a refusal without a message"
        assert "np.float" not in result.output
        assert not left, left
    return False


# --- the number policy ----------------------------------------------------------------------

@BOUNDED
@given(text=number_texts, low=st.one_of(st.none(), st.floats(-1e6, 0.0)),
       high=st.one_of(st.none(), st.floats(0.0, 1e6)))
def test_parse_number_accepts_only_finite_ascii_decimals_in_range(text, low, high):
    value, err = attempt(common.parse_number, text, "--x", low, high, "m")
    if err is not None:
        assert err.code == 2
        assert str(err).startswith("--x = ")
        return
    assert math.isfinite(value)
    assert text.strip().isascii()
    assert "_" not in text
    assert low is None or value >= low
    assert high is None or value <= high
    assert value == float(text)


@BOUNDED
@given(value=st.floats(allow_nan=False, allow_infinity=False))
def test_parse_number_round_trips_every_float(value):
    assert common.parse_number(repr(value), "--x") == value


@BOUNDED
@given(text=number_texts)
def test_parse_integer_refuses_what_is_not_a_whole_ascii_number(text):
    value, err = attempt(common.parse_integer, text, "--n", 0, 1000)
    if err is not None:
        assert err.code == 2
        assert len(str(err)) < 300  # a 40-digit value is shortened
        return
    assert 0 <= value <= 1000
    assert value == int(text)
    assert text.strip().isascii()


# --- the design loader ----------------------------------------------------------------------

BASE = Design.load("wu2017").to_toml()
SCALAR_KEYS = [line.split(" = ")[0] for line in BASE.splitlines()
               if " = " in line and not line.startswith(("name", "#")) and "[" not in line]
toml_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda v: {math.inf: "inf", -math.inf: "-inf"}.get(v, "nan" if math.isnan(v) else repr(v))),
    st.integers(min_value=-10**400, max_value=10**400).map(str),
    st.sampled_from(["1_000", "0.000_001", "1e-300", "\"1\"", "true", "[1.0]", "\u0661"]),
)


def _replaced(key: str, text: str) -> str:
    return "\n".join(f"{key} = {text}" if line.startswith(f"{key} = ") else line
                     for line in BASE.splitlines()) + "\n"


def assert_design_is_safe(design: Design) -> None:
    """What passes the loader overflows nothing the kinematics and dynamics form from it."""
    body, drives, geo = design.body, design.drives, design.geometry
    with np.errstate(all="raise"):
        reflected = drives.gear_ratio**2 * drives.rotor_inertia
        arm = body.arm_mass * geo.L1**2 + body.arm_inertia_com + reflected[0]
        assert np.all(np.isfinite([*reflected, arm, *drives.peak_torque, *drives.max_speed]))
    joints = np.array([[0.3, 0.3, 0.3, 0.0, 0.0]])
    pose = Robot(design).fk(joints)
    assert pose.shape == (1, 5)


@BOUNDED
@given(key=st.sampled_from(SCALAR_KEYS), text=toml_values)
def test_design_values_are_checked_against_plausible_ranges(key, text, tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(_replaced(key, text), encoding="utf-8")
    design, err = attempt(Design.load, path)
    if err is not None:
        message = str(err)  # the file, then the key (or the TOML line, or the keys in conflict)
        assert message.startswith(str(path))
        assert key in message or "line" in message or "[geometry]" in message, message
        return
    assert_design_is_safe(design)


@BOUNDED
@given(key=st.sampled_from(["gear_ratio", "rotor_inertia", "motor_peak_torque",
                            "motor_max_speed", "viscous_friction", "max_jerk"]),
       value=st.floats(allow_nan=False, allow_infinity=False), joint=st.integers(0, 4))
def test_drive_values_are_checked_against_plausible_ranges(key, value, joint, tmp_path):
    data = Design.load("wu2017").to_dict()
    data["drives"][key][joint] = value
    design, err = attempt(Design.from_dict, data)
    if err is not None:
        assert f"{key}[{joint}]" in str(err)
        low, high, _ = PLAUSIBLE[key]
        assert not low <= value <= high
        return
    assert_design_is_safe(design)


@BOUNDED
@given(data=st.one_of(st.binary(max_size=400),
                      st.binary(max_size=60).map(lambda b: BASE.encode()[:300] + b)))
def test_design_files_of_any_bytes_load_or_are_refused(data, tmp_path):
    path = tmp_path / "d.toml"
    path.write_bytes(data)
    _, err = attempt(Design.load, path)
    assert err is None or "d.toml" in str(err)


def test_design_file_number_policy(tmp_path):
    """A byte-order mark is ignored, TOML's ``1_000`` is a number, non-ASCII digits are not."""
    path = tmp_path / "d.toml"
    path.write_bytes(b"\xef\xbb\xbf" + _replaced("arm_mass", "6_000.0e-4").encode())
    assert Design.load(path).body.arm_mass == 0.6
    path.write_text(_replaced("arm_mass", "\u0660.6"), encoding="utf-8")
    with pytest.raises(DesignError, match="not valid TOML"):
        Design.load(path)
    path.write_bytes(BASE.replace("wu2017", "w\u00fc").encode("latin-1"))
    with pytest.raises(DesignError, match="not UTF-8 text"):
        Design.load(path)


# --- the commands' parsers ------------------------------------------------------------------

COMMAND_OPTIONS = [
    (["workspace", "--out", "m.nc", "--quiet"], ["--resolution", "--alpha", "--beta", "--k-min",
                                                "--a-req", "--workers"]),
    (["cyclemap", "--out", "c.nc", "--quiet"], ["--z", "--resolution", "--workers"]),
    (["cyclemap", "--out", "c.nc", "--quiet", "--mm"], ["--z", "--resolution"]),
    (["smoothness", "--out", "s.nc"], ["--dwell", "--gridpoints", "--jerk-scales"]),
    (["synth", "--out", "s", "--points", "0", "--starts", "0"],
     ["--k-min", "--kmin", "--points", "--starts", "--confirm-resolution", "--gridpoints",
      "--pareto"]),
    (["mintime", "--from", "0", "0", "-0.85", "0", "0", "--to", "0.1", "0", "-0.85", "0", "0",
      "--out", "m.csv"], ["--intervals", "--rate", "--floor", "--clearance", "--tool-radius",
                          "--wrist-radius", "--tool-speed"]),
    (["excite", "--out", "e.csv"], ["--period", "--harmonics", "--rate", "--margin", "--seed",
                                    "--max-iter"]),
    (["calibration-poses", "--out", "p.csv"], ["--n", "--noise", "--candidates", "--seed"]),
]


@pytest.mark.parametrize(("base", "options"), COMMAND_OPTIONS,
                         ids=[c[0][0] + ("-mm" if "--mm" in c[0] else "") for c in COMMAND_OPTIONS])
@COMMANDS
@given(data=st.data())
def test_command_options_refuse_or_reach_the_work_in_range(gated, base, options, data):
    option = data.draw(st.sampled_from(options))
    text = data.draw(number_texts)
    result, left = invoke([*base, option, text])
    if assert_front_door(result, left) and option in ("--resolution", "--z"):
        value = float(text) / (1e3 if "--mm" in base else 1.0)
        assert (1e-4 <= value <= 1.0) if option == "--resolution" else abs(value) <= 10.0


@COMMANDS
@given(values=st.lists(number_texts, min_size=5, max_size=5), command=st.sampled_from(["ik", "fk"]),
       mm=st.booleans(), deg=st.booleans())
def test_ik_fk_values_end_in_a_documented_code(values, command, mm, deg):
    flags = ["--mm"] * mm + ["--deg"] * deg
    result, left = invoke([command, *values, *flags])
    assert_front_door(result, left)


@COMMANDS
@given(rows=st.lists(st.lists(number_texts, min_size=4, max_size=6), min_size=1, max_size=4),
       header=st.sampled_from(["x,y,z,alpha,beta", "\ufeffx,y,z,alpha,beta", "x,y,z",
                               "X_MM,y,z,alpha,beta"]))
def test_ik_batches_of_any_csv_end_in_a_documented_code(rows, header, tmp_path):
    source = tmp_path / "in.csv"
    source.write_text("\n".join([header, *(",".join(r) for r in rows)]) + "\n",
                      encoding="utf-8")
    out = tmp_path / "out.csv"
    result = CliRunner().invoke(app, ["ik", "--in", str(source), "--out", str(out), "--mm"],
                                catch_exceptions=True)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.output
    assert result.exit_code in (0, 2, 3)
    assert out.exists() == (result.exit_code != 2)
    out.unlink(missing_ok=True)


@COMMANDS
@given(target=st.sampled_from(["", " ", ".", "nofolder/x", "/proc/x", "/dev/null/x", "a\x00b"]),
       command=st.sampled_from(["ik-batch", "workspace", "cyclemap", "smoothness", "synth",
                                "report"]))
def test_output_paths_are_checked_before_any_work(gated, target, command):
    argv = {"ik-batch": ["ik", "--in", "/dev/null", "--out", target],
            "workspace": ["workspace", "--out", target, "--quiet"],
            "cyclemap": ["cyclemap", "--out", target, "--quiet"],
            "smoothness": ["smoothness", "--out", target],
            "synth": ["synth", "--out", target],
            "report": ["report", "--only", "paper", "--out", target]}[command]
    result, left = invoke(argv)
    if target in (".", " ") and command in ("synth", "report"):  # folders: "." is one
        return
    assert not assert_front_door(result, left), f"{argv} reached the work"
    assert result.exit_code == 2


def test_the_former_kmin_spelling_still_works_but_is_hidden(gated):
    new, _ = invoke(["synth", "--out", "s", "--k-min", "0.31", "--points", "0"])
    old, _ = invoke(["synth", "--out", "s", "--kmin", "0.31", "--points", "0"])
    assert isinstance(new.exception, Reached)
    assert isinstance(old.exception, Reached)
    assert new.exception.args[0][0].k_min == old.exception.args[0][0].k_min == 0.31
    help_text = CliRunner().invoke(app, ["synth", "--help"]).output
    assert "--k-min" in help_text
    assert "--kmin" not in help_text


def test_synthesis_module_is_registered():
    assert synthesis.PROBLEMS


def test_cyclemap_z_and_resolution_follow_mm(gated):
    result, _ = invoke(["cyclemap", "--z", "-850", "--resolution", "100", "--mm", "--out",
                        "c.nc", "--quiet"])
    assert isinstance(result.exception, Reached), result.output
    config = result.exception.args[0][1]
    assert config.cz == pytest.approx(-0.85)
    assert np.diff(config.cx)[0] == pytest.approx(0.1)
    assert "at z = -850 mm" in result.output


def test_report_help_tells_the_quick_time_and_checks_before_work(gated):
    help_text = " ".join(CliRunner().invoke(app, ["report", "--help"]).output.split())
    assert "about 35 s" in help_text
    assert "~2 min" not in help_text
    result, left = invoke(["report", "--only", "paper,nosuch", "--out", "r"])
    assert result.exit_code == 2
    assert "unknown section(s) nosuch" in result.output
    assert not left


def test_cyclemap_defaults_are_si_whatever_the_flags(gated):
    result, _ = invoke(["cyclemap", "--mm", "--out", "c.nc", "--quiet"])
    assert isinstance(result.exception, Reached), result.output
    config = result.exception.args[0][1]
    assert config.cz == -0.85
    assert np.diff(config.cx)[0] == pytest.approx(0.05)


def test_a_damaged_chunk_on_resume_is_one_line_on_stderr(capsys):
    import warnings

    from hybrid5.studies import sweep

    def resumed():
        warnings.warn("work folder 'm.nc.chunks': chunk-000002.npz is damaged (truncated or not "
                      "an .npz file); computing chunk 2 again", sweep.DamagedChunkWarning,
                      stacklevel=1)
        return 42

    assert workspace._run_guarded(resumed, "workspace") == 42
    assert capsys.readouterr().err == (
        "hybrid5 workspace: warning: work folder 'm.nc.chunks': chunk-000002.npz is damaged "
        "(truncated or not an .npz file); computing chunk 2 again\n")
