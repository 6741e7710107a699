"""``hybrid5 simulate``: a trajectory file executed in MuJoCo under a controller.

The work is :func:`hybrid5.studies.execution.simulate`; this module reads the trajectory
(:func:`hybrid5.studies.trajectory_file.read_trajectory`) and the optional TOML, merges the
options over it, validates every output path before the run and writes the results atomically.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from hybrid5.kinematics.files import save_figure
from hybrid5.optim.status import SolverError

from . import app
from .common import (
    EXIT_OK,
    CliError,
    DesignOption,
    atomic_outputs,
    check_output_file,
    check_size,
    exit_on_error,
    help_text,
    load_robot,
    number,
    working,
)

#: MuJoCo diverged (a bug to report, or a plant far off its model).
EXIT_NUMERICAL = 5

SIMULATE_EXIT_HELP = (
    "Exit codes: 0 success; 2 bad input (unknown option or TOML key, non-finite value, malformed "
    "trajectory, a sample outside the joint ranges, a trajectory planned for another design; "
    "nothing is written); 5 the simulation diverged."
)
#: Tool-tip columns added to the trajectory columns of the output CSV (m).
TIP_COLUMNS = ("x_m", "y_m", "z_m")

Opt = typer.Option


#: Parsers of the number options (decimal ASCII, finite; ranges checked with the TOML's values).
NUM, INT = number(), number(integer=True)
#: Upper ends of the gains and the noise (the TOML's values check their lower ends): a bandwidth
#: beyond 10 kHz, a damping ratio beyond 100 or 1 rad of encoder noise is no controller.
BANDWIDTH, DAMPING, ENC = number(None, 1e4, "Hz"), number(None, 100.0), number(None, 1.0, "rad")
#: Memory (bytes) per control period of a run (references, feedforward, logs: about 20 arrays
#: of 5 floats) and wall time (s) per period and per physics step on this machine (estimates).
PERIOD_BYTES = 1000
PERIOD_SECONDS = 3e-5
STEP_SECONDS = 2e-5


def _simulate(
    infile: Annotated[Path, Opt("--in", help="Trajectory CSV (hybrid5 topp --out; t, joints "
                                             "and rates are used).")],
    out: Annotated[Path, Opt("--out", help="CSV to write: t, the simulated joints and rates, "
                                           "the commanded torques, the tool tip.")],
    design: DesignOption = "wu2017",
    config: Annotated[Path | None, Opt("--config", help="TOML with [controller], [mismatch], "
                                                        "[encoder], hold_s, settle_s; options "
                                                        "given override it.")] = None,
    law: Annotated[str | None, Opt("--law", metavar="computed_torque|pd",
                                   help="Control law (default computed_torque: inverse-dynamics "
                                        "feedforward + PD).")] = None,
    rate: Annotated[float | None, Opt("--rate", parser=NUM, help="Control rate (Hz), default 1000.")] = None,
    substeps: Annotated[int | None, Opt("--substeps", parser=INT, help="Physics steps per control period "
                                                           "(default 10).")] = None,
    bandwidth: Annotated[float | None, Opt("--bandwidth", parser=BANDWIDTH, help="Natural frequency of the "
                                                               "default gains (Hz), default "
                                                               "20.")] = None,
    damping: Annotated[float | None, Opt("--damping", parser=DAMPING, help="Damping ratio of the default "
                                                           "gains, default 1.")] = None,
    payload: Annotated[float | None, Opt("--payload", parser=NUM, help="Payload mass added to the plant, "
                                                           "unknown to the controller (kg).")]
    = None,
    mass_scale: Annotated[float | None, Opt("--mass-scale", parser=NUM, help="Factor on the plant's body "
                                                                 "masses and inertias.")] = None,
    viscous: Annotated[float | None, Opt("--viscous", parser=NUM, help="Viscous friction added to every "
                                                           "plant joint (N m s/rad).")] = None,
    coulomb: Annotated[float | None, Opt("--coulomb", parser=NUM, help="Coulomb friction added to every "
                                                           "plant joint (N m).")] = None,
    encoder_counts: Annotated[int | None, Opt("--encoder-counts", parser=INT, help="Encoder counts per "
                                                                       "motor revolution (0 "
                                                                       "ideal).")] = None,
    encoder_noise: Annotated[float | None, Opt("--encoder-noise", parser=ENC, help="Encoder noise, standard "
                                                                       "deviation (rad, joint "
                                                                       "side).")] = None,
    seed: Annotated[int | None, Opt("--seed", parser=INT, help="Seed of the encoder noise.")] = None,
    hold: Annotated[float | None, Opt("--hold", parser=NUM, help="Run on after the motion (s), default "
                                                     "0.1.")] = None,
    settle: Annotated[float | None, Opt("--settle", parser=NUM, help="Settling time of the summary's "
                                                         "settled error (s), default 0.05.")]
    = None,
    summary: Annotated[Path | None, Opt("--summary", help="JSON summary; default next to --out "
                                                          "with suffix .json.")] = None,
    figure: Annotated[Path | None, Opt("--figure", help="PNG of the tracking error over "
                                                        "time.")] = None,
    video: Annotated[Path | None, Opt("--video", help="Video of the run (.mp4 or .gif), the "
                                                      "planned path drawn.")] = None,
    slowdown: Annotated[float, Opt("--slowdown", parser=NUM, help="Video: times slower than real "
                                                      "time.")] = 10.0,
) -> None:
    options = {
        "controller": {"law": law, "rate_hz": rate, "substeps": substeps,
                       "bandwidth_hz": bandwidth, "damping_ratio": damping},
        "mismatch": {"payload_mass": payload, "mass_scale": mass_scale,
                     "viscous_friction": viscous, "coulomb_friction": coulomb},
        "encoder": {"counts_per_rev": encoder_counts, "noise_rad": encoder_noise, "seed": seed},
        "hold_s": hold, "settle_s": settle,
    }
    with exit_on_error("simulate"):
        code = run_simulate(infile=infile, out=out, design=design, config=config,
                            options=options, summary=summary, figure=figure, video=video,
                            slowdown=slowdown)
    raise typer.Exit(code)


_simulate.__doc__ = help_text(f"""
    Execute a trajectory in MuJoCo (the design's MJCF model, the closed chain) under a
    controller at a fixed rate: computed torque (our inverse dynamics as feedforward) plus PD,
    or plain PD; torques saturated at the drives' peak torques; optional model mismatch
    (payload, masses, friction) and encoder quantisation and noise, from the options or a TOML.

    Writes the simulated joints, rates, commanded torques and tool tip (CSV, SI) and a JSON
    summary of the tool-tip tracking error (max and RMS during the motion, at its end and after
    the settling time), the time in saturation and the peak torque use; optionally a figure of
    the error and a video.

    {SIMULATE_EXIT_HELP}
""")
app.command("simulate", help=_simulate.__doc__)(_simulate)


def _merged(config: Path | None, options: dict[str, Any]) -> dict[str, Any]:
    """The TOML's tables with the given options (not None) written over them."""
    data: dict[str, Any] = {}
    if config is not None:
        try:
            data = tomllib.loads(config.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as err:
            raise CliError(f"--config {config}: not valid TOML: {err}") from None
        except UnicodeDecodeError as err:
            raise CliError(f"--config {config}: not UTF-8 text ({err.reason})") from None
    for key, value in options.items():
        if isinstance(value, dict):
            given = {k: v for k, v in value.items() if v is not None}
            if given:
                table = data.setdefault(key, {})
                if not isinstance(table, dict):
                    raise CliError(f"--config {config}: [{key}] must be a table")
                table.update(given)
        elif value is not None:
            data[key] = value
    return data


def _check_outputs(paths: dict[str, Path | None], suffixes: dict[str, tuple[str, ...]]) -> None:
    seen: dict[Path, str] = {}
    for option, path in paths.items():
        if path is None:
            continue
        if path.suffix.lower() not in suffixes[option]:
            raise CliError(f"{option} {str(path)!r}: expected a name ending in "
                           f"{' or '.join(suffixes[option])}")
        if not path.parent.is_dir():
            raise CliError(f"{option}: output folder {str(path.parent)!r} does not exist")
        resolved = path.resolve()
        if resolved in seen:
            raise CliError(f"{option} and {seen[resolved]} are the same file {str(path)!r}")
        seen[resolved] = option


def run_simulate(*, infile: Path, out: Path, design: str, config: Path | None,
                 options: dict[str, Any], summary: Path | None, figure: Path | None,
                 video: Path | None, slowdown: float = 10.0) -> int:
    """The command's work; returns the exit code (errors raise :class:`CliError`)."""
    from hybrid5.studies.execution import SimulationConfig, simulate
    from hybrid5.studies.report_base import shared_dynamics
    from hybrid5.studies.trajectory_file import read_trajectory

    check_output_file(out, "--out", suffix=".csv")  # before with_suffix: '' or '.' is a folder
    summary = out.with_suffix(".json") if summary is None else summary
    _check_outputs({"--out": out, "--summary": summary, "--figure": figure, "--video": video,
                    "--in": None},
                   {"--out": (".csv",), "--summary": (".json",), "--figure": (".png",),
                    "--video": (".mp4", ".gif")})
    if infile.resolve() in {p.resolve() for p in (out, summary, figure, video) if p}:
        raise CliError(f"--in {str(infile)!r} is also an output")
    source = "--config " + str(config) if config else "options"
    sim_config = SimulationConfig.from_dict(_merged(config, options), source=source)
    robot = load_robot(design)
    if video is not None:
        from hybrid5.studies.execution.video import gl_unavailable

        reason = gl_unavailable()
        if reason is not None:
            raise CliError(f"--video: {reason}")
        if not (np.isfinite(slowdown) and slowdown > 0):
            raise CliError(f"--slowdown = {slowdown!r}: must be a finite number > 0")
    trajectory = read_trajectory(infile, need=("q", "qd"))
    ctl = sim_config.controller
    periods = (float(trajectory.t[-1] - trajectory.t[0]) + sim_config.hold_s) * ctl.rate_hz
    check_size(f"the run at --rate {ctl.rate_hz:g} Hz with --substeps {ctl.substeps} "
               f"({periods:.3g} control periods)", periods, PERIOD_BYTES,
               PERIOD_SECONDS + ctl.substeps * STEP_SECONDS)
    if video is not None:  # every frame is held in memory (a GIF is written at once)
        from hybrid5.studies.execution.video import write_video

        frame = write_video.__kwdefaults__
        frames = periods / ctl.rate_hz * slowdown * frame["fps"]
        check_size(f"--video at --slowdown {slowdown:g} ({frames:.3g} frames)", frames,
                   3 * frame["width"] * frame["height"])
    try:
        with working(f"simulate: {periods:.0f} control periods at {ctl.rate_hz:g} Hz "
                     f"({ctl.substeps} physics steps each)"):
            result = simulate(robot.design, trajectory, sim_config,
                              dynamics=shared_dynamics(robot.design))
    except SolverError as err:
        raise CliError(str(err), EXIT_NUMERICAL) from None
    written = [str(out), str(summary)]
    # CSV and summary renamed together, only after the video and the figure are written
    with atomic_outputs(out, summary) as (tmp_csv, tmp_json):
        write_simulation(tmp_csv, result, command=f"hybrid5 simulate --in {infile}")
        result.write_summary(tmp_json)
        if video is not None:
            with working(f"simulate: rendering {video}"):
                info = write_video(result, video, slowdown=slowdown)
        if figure is not None:
            from hybrid5.studies.execution.plots import plot_tracking

            save_figure(plot_tracking({infile.name: result},
                                      title=f"hybrid5 simulate {infile.name}, design "
                                            f"{robot.design.name}"), figure)
            written.append(str(figure))
        if video is not None:
            written.append(f"{video} ({info.frames} frames)")
    tr = result.tracking
    use = ", ".join(f"{100 * u:.0f}" for u in tr.peak_torque_use)
    typer.echo(f"tool-tip error: max {1e3 * tr.max_error_m:.3g} mm during the motion (RMS "
               f"{1e3 * tr.rms_error_m:.3g}), {1e3 * tr.end_error_m:.3g} mm at its end, "
               f"{1e3 * tr.settled_error_m:.3g} mm from {1e3 * tr.settle_s:g} ms after it; "
               f"saturated {1e3 * tr.saturation_time_s:.0f} ms; peak torque use {use} %; "
               f"wrote {', '.join(written)}")
    return EXIT_OK


def write_simulation(path: Path, result, *, command: str) -> Path:
    """The run as a trajectory file (:func:`~hybrid5.studies.trajectory_file.write_trajectory`:
    ``t_s``, the joints and rates, the commanded torques ``tau1_Nm..``, then the tool-tip
    columns ``x_m, y_m, z_m``), atomically."""
    from hybrid5.studies.trajectory_file import Trajectory, write_trajectory

    ds = result.dataset
    trajectory = Trajectory(ds["time"].values, ds["q"].values, qd=ds["qd"].values,
                            tau=ds["tau"].values)
    tip = ds["tip"].values
    meta = {"command": command, "design": ds.attrs["design"],
            "design_digest": ds.attrs["design_digest"], "simulation": result.tracking.law}
    return write_trajectory(path, trajectory, metadata=meta,
                            extra=dict(zip(TIP_COLUMNS, tip.T, strict=True)))
