"""Fuzz of the whole command line: several hundred malformed or extreme invocations.

Every ``hybrid5`` command is called with bad and extreme values of each option (1e308, 1e-300,
nan, inf, 0, -0, negative, text, ``1_000``, non-ASCII digits, empty), with broken design files
(binary, non-UTF-8, BOM, huge and tiny values), truncated, binary, empty or missing input files
and folders in their place, and bad output paths (empty, a folder, a missing folder, /proc).
The commands of the second wave (simulate, codegen, identify, excite, calibrate, tolerance,
calibration-poses, pareto, payload, workspace --stiffness) run on valid inputs made once at the
start (:func:`prepared_inputs`). Each invocation runs in a fresh folder, in a worker process
(restarted after a timeout), and is judged on what the documented contract says:

* the exit code is one of 0, 2, 3, 4, 5 (never 1, never a traceback);
* a failing invocation (code != 0) leaves no file behind in its folder (nothing partial);
* no message shows a numpy repr (``np.float64(...)``);
* it finishes within ``--timeout`` seconds (no silent hour-long run).

Prints one line per finding and a count per command; exit code 1 if anything was found.
``python benchmarks/fuzz_cli.py --only ik,fk`` restricts the commands; ``--list`` prints the
invocations without running them. Not a timing benchmark: nothing here is compared to a
baseline.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BAD_NUMBERS = ("1e308", "-1e308", "1e-300", "nan", "inf", "0", "-1", "abc", "", "1_000",
               "\u0661\u0662", "0x10", "1e309")
ALLOWED_CODES = {0, 2, 3, 4, 5}

POSE_CSV = "x,y,z,alpha,beta\n0,0,-0.9,0,0\n"
JOINT_CSV = "theta1,theta2,theta3,alpha,beta\n0.2,0.2,0.2,0,0\n"
TRAJ_HEADER = "t," + ",".join(f"{p}{j}" for p in ("q", "qd", "qdd") for j in range(1, 6))

#: Files each case may refer to, created in its folder before the call (never judged as output).
INPUTS = {
    "poses.csv": POSE_CSV,
    "joints.csv": JOINT_CSV,
    "bom.csv": "\ufeff" + POSE_CSV,
    "truncated.csv": "x,y,z,alpha,beta\n0,0,-0.9,0\n",
    "huge.csv": "x,y,z,alpha,beta\n1e308,1e308,-1e308,0,0\n",
    "text.csv": "x,y,z,alpha,beta\n0,0,-0.9,zero,0\n",
    "empty.csv": "",
    "quote.csv": 'x,y,z,alpha,beta\n"0,0,-0.9,0,0\n',
    "line.csv": "x,y,z,alpha,beta\n0,0,-0.85,0,0\n0.1,0,-0.85,0,0\n",
    "dup.csv": "x,y,z,alpha,beta\n0,0,-0.85,0,0\n0,0,-0.85,0,0\n",
    "farline.csv": "x,y,z,alpha,beta\n0,0,-0.85,0,0\n1e308,0,-0.85,0,0\n",
    "traj.csv": TRAJ_HEADER + "\n0," + ",".join(["0.2"] * 3 + ["0"] * 12) + "\n",
    "traj_huge.csv": TRAJ_HEADER + "\n0," + ",".join(["0.2"] * 3 + ["0"] * 2 + ["1e308"] * 10)
    + "\n",
}
BINARY = bytes(range(256)) * 4
#: Options that keep a valid synth or smoothness invocation short.
CHEAP_SYNTH = ("--points", "0", "--starts", "0", "--pareto", "", "--confirm-resolution", "0")
CHEAP_SMOOTH = ("--jerk-scales", "1", "--gridpoints", "40")


def design_variants(base: str) -> dict[str, bytes]:
    """Design files: the shipped one with one value replaced, and broken encodings."""
    out = {"binary.toml": BINARY, "latin1.toml": base.replace("wu2017", "w\u00fc").encode("latin-1"),
           "bom.toml": b"\xef\xbb\xbf" + base.encode(), "empty.toml": b"",
           "underscore.toml": base.replace("gear_ratio = [20.0,", "gear_ratio = [2_0,").encode(),
           "arabic.toml": base.replace("L1 = 0.350", "L1 = \u0660.350").encode()}
    for key, value in (("R", "1e308"), ("L1", "1e308"), ("L2", "1e-300"), ("L5", "1e308"),
                       ("platform_mass", "1e308"), ("arm_inertia_com", "1e308"),
                       ("forearm_mass", "1e-300"), ("tool_com", "1e308"), ("cone", "1e-300")):
        lines = [f"{key} = {value}" if line.split("=")[0].strip() == key else line
                 for line in base.splitlines()]
        out[f"{key}_{value}.toml"] = ("\n".join(lines) + "\n").encode()
    for key, value in (("gear_ratio", "[1e308, 20.0, 20.0, 50.0, 50.0]"),
                       ("motor_peak_torque", "[1e-300, 3.8, 3.8, 0.95, 0.95]"),
                       ("motor_max_speed", "[1e308, 523.6, 523.6, 628.3, 628.3]"),
                       ("rotor_inertia", "[1e308, 3.4e-5, 3.4e-5, 5e-6, 5e-6]"),
                       ("max_jerk", "[1e-300, 2e4, 2e4, 4e4, 4e4]")):
        lines = [f"{key} = {value}" if line.split("=")[0].strip() == key else line
                 for line in base.splitlines()]
        out[f"{key}_{value.split(',')[0][1:]}.toml"] = ("\n".join(lines) + "\n").encode()
    return out


def cases(base_design: str) -> list[tuple[str, list[str]]]:
    """``(command, argv)`` of every invocation (argv without the program name)."""
    out: list[tuple[str, list[str]]] = []

    def add(*argv: str) -> None:
        out.append((argv[0], list(argv)))

    # --- numbers in every numeric option, per command (with cheap settings otherwise) -----
    numeric = {
        "ik": [("ik", "{v}", "0", "-0.9", "0", "0"), ("ik", "0", "0", "-0.9", "{v}", "0"),
               ("ik", "0", "0", "{v}", "0", "0", "--mm")],
        "fk": [("fk", "{v}", "0.2", "0.2", "0", "0"), ("fk", "0.2", "0.2", "0.2", "0", "{v}",
                                                       "--deg")],
        "workspace": [("workspace", "--resolution", "{v}", "--out", "m.nc", "--quiet"),
                      ("workspace", "--resolution", "0.1", "--alpha", "{v}", "--out", "m.nc",
                       "--quiet"),
                      ("workspace", "--resolution", "0.1", "--beta", "{v}", "--deg", "--out",
                       "m.nc", "--quiet"),
                      ("workspace", "--resolution", "0.1", "--k-min", "{v}", "--out", "m.nc",
                       "--quiet"),
                      ("workspace", "--resolution", "0.1", "--a-req", "{v}", "--out", "m.nc",
                       "--quiet"),
                      ("workspace", "--resolution", "0.1", "--workers", "{v}", "--out", "m.nc",
                       "--quiet")],
        "cyclemap": [("cyclemap", "--z", "{v}", "--resolution", "0.2", "--out", "c.nc",
                      "--quiet"),
                     ("cyclemap", "--resolution", "{v}", "--out", "c.nc", "--quiet")],
        "synth": [("synth", "--out", "s", "--k-min", "{v}", *CHEAP_SYNTH),
                  ("synth", "--out", "s", "--workspace", "{v}", "0.2", "-0.7", *CHEAP_SYNTH),
                  ("synth", "--out", "s", "--points", "{v}", "--starts", "0", "--pareto", "",
                   "--confirm-resolution", "0"),
                  ("synth", "--out", "s", "--starts", "{v}", "--points", "0", "--pareto", "",
                   "--confirm-resolution", "0"),
                  ("synth", "--out", "s", "--confirm-resolution", "{v}", "--points", "0",
                   "--starts", "0", "--pareto", "")],
        "smoothness": [("smoothness", "--dwell", "{v}", "--out", "s.nc", *CHEAP_SMOOTH),
                       ("smoothness", "--gridpoints", "{v}", "--out", "s.nc", "--jerk-scales",
                        "1"),
                       ("smoothness", "--jerk-scales", "{v}", "--out", "s.nc", "--gridpoints",
                        "40"),
                       ("smoothness", "--center", "0", "0", "{v}", "--out", "s.nc",
                        *CHEAP_SMOOTH)],
        "mjcf": [("mjcf", "--out", "m.xml", "--timestep", "{v}")],
        "topp": [("topp", "--cycle", "--out", "t.csv", "--rate", "{v}"),
                 ("topp", "--cycle", "--out", "t.csv", "--gridpoints", "{v}"),
                 ("topp", "--cycle", "--out", "t.csv", "--tool-speed", "{v}"),
                 ("topp", "--cycle", "--out", "t.csv", "--blend-radius", "{v}"),
                 ("topp", "--cycle", "--out", "t.csv", "--center", "0", "0", "{v}")],
        "mintime": [("mintime", "--from", "0", "0", "-0.85", "0", "0", "--to", "0.1", "0",
                     "-0.85", "0", "0", "--out", "m.csv", "--intervals", "{v}"),
                    ("mintime", "--from", "{v}", "0", "-0.85", "0", "0", "--to", "0.1", "0",
                     "-0.85", "0", "0", "--out", "m.csv"),
                    ("mintime", "--from", "0", "0", "-0.85", "0", "0", "--to", "0.1", "0",
                     "-0.85", "0", "0", "--out", "m.csv", "--rate", "{v}")],
    }
    for templates in numeric.values():
        for template in templates:
            for v in BAD_NUMBERS:
                add(*(a.replace("{v}", v) for a in template))
    # --- design files on every command ----------------------------------------------------
    per_command = {
        "ik": ("ik", "0", "0", "-0.9", "0", "0"), "fk": ("fk", "0.2", "0.2", "0.2", "0", "0"),
        "workspace": ("workspace", "--resolution", "0.1", "--out", "m.nc", "--quiet"),
        "cyclemap": ("cyclemap", "--resolution", "0.2", "--out", "c.nc", "--quiet"),
        "mjcf": ("mjcf", "--out", "m.xml"),
        "torques": ("torques", "--in", "traj.csv", "--out", "tau.csv"),
        "topp": ("topp", "--waypoints", "line.csv", "--out", "t.csv", "--gridpoints", "50"),
        "smoothness": ("smoothness", "--jerk-scales", "1", "--gridpoints", "40", "--out",
                       "s.nc"),
        "report": ("report", "--only", "paper", "--out", "r"),
    }
    for name in design_variants(base_design):
        for argv in per_command.values():
            add(*argv, "--design", name)
    # --- output paths ---------------------------------------------------------------------
    outs = {"ik": ("ik", "--in", "poses.csv", "--out", "{o}"),
            "fk": ("fk", "--in", "joints.csv", "--out", "{o}"),
            "workspace": ("workspace", "--resolution", "0.1", "--out", "{o}", "--quiet"),
            "workspace-plots": ("workspace", "--resolution", "0.1", "--out", "m.nc", "--plots",
                                "{o}", "--quiet"),
            "cyclemap": ("cyclemap", "--resolution", "0.2", "--out", "{o}", "--quiet"),
            "synth": ("synth", "--out", "{o}", *CHEAP_SYNTH),
            "smoothness": ("smoothness", "--out", "{o}"),
            "smoothness-plots": ("smoothness", "--out", "s.nc", "--plots", "{o}",
                                 "--jerk-scales", "1", "--gridpoints", "20"),
            "report": ("report", "--only", "paper", "--out", "{o}"),
            "mjcf": ("mjcf", "--out", "{o}"),
            "torques": ("torques", "--in", "traj.csv", "--out", "{o}"),
            "topp": ("topp", "--waypoints", "line.csv", "--out", "{o}"),
            "topp-summary": ("topp", "--waypoints", "line.csv", "--out", "t.csv", "--summary",
                             "{o}"),
            "mintime": ("mintime", "--from", "0", "0", "-0.85", "0", "0", "--to", "0.1", "0",
                        "-0.85", "0", "0", "--out", "{o}", "--intervals", "20")}
    for argv in outs.values():
        for target in ("", "nofolder/x.out", ".", "/proc/x.out", "poses.csv/x"):
            add(*(a.replace("{o}", target) for a in argv))
    # --- input files and the chunk folders ------------------------------------------------
    for name in ("bom.csv", "truncated.csv", "huge.csv", "text.csv", "empty.csv", "quote.csv",
                 "nosuch.csv", ".", "binary.toml"):
        add("ik", "--in", name)
        add("fk", "--in", name, "--deg")
        add("topp", "--waypoints", name, "--out", "t.csv")
        add("torques", "--in", name, "--out", "tau.csv")
    add("torques", "--in", "traj_huge.csv", "--out", "tau.csv")
    add("topp", "--waypoints", "dup.csv", "--out", "t.csv")
    add("topp", "--waypoints", "farline.csv", "--out", "t.csv")
    for sched in ("tcp://127.0.0.1:1", "nonsense address", "tcp://127.0.0.1:99999"):
        add("workspace", "--resolution", "0.1", "--scheduler", sched, "--out", "m.nc", "--quiet")
        add("cyclemap", "--resolution", "0.2", "--scheduler", sched, "--out", "c.nc", "--quiet")
        add("synth", "--out", "s", "--scheduler", sched, "--starts", "0", "--pareto", "",
            "--confirm-resolution", "0")
    add("workspace", "--resolution", "0.002", "--out", "m.nc", "--quiet")
    add("workspace", "--resolution", "0.1", "--beta", "1e6", "--out", "m.nc", "--quiet")
    add("cyclemap", "--z", "-850", "--mm", "--resolution", "0.2", "--out", "c.nc", "--quiet")
    add("report", "--only", "nosuch", "--out", "r")
    add("report", "--only", "", "--out", "r")
    add("synth", "--out", "s", "--kmin", "0.3", "--points", "0", "--starts", "0", "--pareto", "x")
    add("synth", "--out", "s", "--kmin", "0.3", *CHEAP_SYNTH)
    add("synth", "--out", "s", "--problem", "nosuch")
    add("synth", "--out", "s", "--vary", "nosuch")
    add("mintime", "--from", "0", "0", "-0.85", "0", "0", "--to", "0", "0", "-0.85", "0", "0",
        "--out", "m.csv")
    out += later_cases()
    return out


#: Values of the numeric options of the commands added later (a shorter list: each valid one
#: may run a simulation or a solve).
LATER_NUMBERS = ("1e308", "nan", "inf", "-0", "0", "-1", "abc", "", "1_000", "1e309")
#: Cheap valid settings of the later commands.
CHEAP_EXCITE = ("--period", "1", "--harmonics", "2", "--rate", "50", "--max-iter", "3")
CHEAP_POSES = ("--n", "6", "--candidates", "30")
CHEAP_PARETO = ("--levels", "0.3", "--generations", "0", "--gridpoints", "12")
CHEAP_PAYLOAD = ("--masses", "2", "--gridpoints", "40", "--no-jerk")
#: Broken input files of the later commands (names in INPUTS or made by ``prepared_inputs``).
BROKEN_INPUTS = ("binary.toml", "empty.csv", "truncated_cycle.csv", "text.csv", ".",
                 "nosuch.csv", "huge.csv")


def later_cases() -> list[tuple[str, list[str]]]:
    """The commands added in the second wave: simulate, codegen, identify, excite, calibrate,
    tolerance, calibration-poses, pareto, payload and workspace --stiffness."""
    out: list[tuple[str, list[str]]] = []

    def add(*argv: str) -> None:
        out.append((argv[0], list(argv)))

    numeric = [
        *[("simulate", "--in", "cycle.csv", "--out", "sim.csv", option, "{v}")
          for option in ("--rate", "--substeps", "--bandwidth", "--damping", "--payload",
                         "--mass-scale", "--viscous", "--encoder-counts", "--encoder-noise",
                         "--hold", "--settle")],
        ("simulate", "--in", "cycle.csv", "--out", "sim.csv", "--video", "v.gif", "--slowdown",
         "{v}"),
        ("identify", "--in", "cycle.csv", "--out", "id.toml", "--filter", "{v}"),
        *[("excite", "--out", "ex.csv", *CHEAP_EXCITE, option, "{v}")
          for option in ("--period", "--harmonics", "--rate", "--margin", "--seed",
                         "--max-iter")],
        *[("calibrate", "--in", "meas.csv", "--out", "cal.toml", option, "{v}")
          for option in ("--noise", "--folds")],
        ("tolerance", "--spec", "tol.toml", "--out", "tol.nc", "--quiet", "--workers", "{v}"),
        *[("calibration-poses", "--out", "p.csv", *CHEAP_POSES, option, "{v}")
          for option in ("--n", "--noise", "--candidates", "--seed")],
        *[("pareto", "--out", "pf", *CHEAP_PARETO, option, "{v}")
          for option in ("--gridpoints", "--population", "--generations",
                         "--population-gridpoints", "--f-min", "--kmin", "--workers")],
        ("pareto", "--out", "pf", "--generations", "0", "--gridpoints", "12", "--levels", "{v}"),
        *[("payload", "--out", "pl", *CHEAP_PAYLOAD, option, "{v}")
          for option in ("--dwell", "--masses", "--gridpoints")],
        ("payload", "--out", "pl", *CHEAP_PAYLOAD, "--center", "0", "0", "{v}"),
        ("workspace", "--stiffness", "--resolution", "{v}", "--out", "m.nc", "--quiet"),
        ("workspace", "--stiffness", "--resolution", "0.1", "--k-min", "{v}", "--out", "m.nc",
         "--quiet"),
    ]
    for template in numeric:
        for v in LATER_NUMBERS:
            add(*(a.replace("{v}", v) for a in template))
    # broken input files
    for name in BROKEN_INPUTS:
        add("simulate", "--in", name, "--out", "sim.csv")
        add("simulate", "--in", "cycle.csv", "--out", "sim.csv", "--config", name)
        add("identify", "--in", name, "--out", "id.toml")
        add("calibrate", "--in", name, "--out", "cal.toml")
        add("tolerance", "--spec", name, "--out", "tol.nc", "--quiet")
    for name in ("binary.toml", "empty.toml", "L1_1e308.toml", "latin1.toml", "."):
        add("codegen", "--out", "c", "--design", name)
        add("excite", "--out", "ex.csv", *CHEAP_EXCITE, "--design", name)
        add("calibration-poses", "--out", "p.csv", *CHEAP_POSES, "--design", name)
        add("payload", "--out", "pl", *CHEAP_PAYLOAD, "--design", name)
        add("pareto", "--out", "pf", *CHEAP_PARETO, "--design", name)
        add("workspace", "--stiffness", "--resolution", "0.1", "--out", "m.nc", "--quiet",
            "--design", name)
    # text options
    for value in ("", "nosuch", "L1,,L2", "\u00e9"):
        add("identify", "--in", "cycle.csv", "--out", "id.toml", "--unknown", value)
        add("calibration-poses", "--out", "p.csv", *CHEAP_POSES, "--criterion", value)
        add("pareto", "--out", "pf", *CHEAP_PARETO, "--objectives", value)
        add("pareto", "--out", "pf", *CHEAP_PARETO, "--vary", value)
        add("simulate", "--in", "cycle.csv", "--out", "sim.csv", "--law", value)
    # output paths (unwritable, folders, missing folders, existing files of another kind)
    outs = {"simulate": ("simulate", "--in", "cycle.csv", "--out", "{o}"),
            "simulate-figure": ("simulate", "--in", "cycle.csv", "--out", "s.csv", "--figure",
                                "{o}"),
            "simulate-video": ("simulate", "--in", "cycle.csv", "--out", "s.csv", "--video",
                               "{o}"),
            "codegen": ("codegen", "--out", "{o}"),
            "identify": ("identify", "--in", "cycle.csv", "--out", "{o}"),
            "excite": ("excite", "--out", "{o}", *CHEAP_EXCITE),
            "calibrate": ("calibrate", "--in", "meas.csv", "--out", "{o}"),
            "calibrate-report": ("calibrate", "--in", "meas.csv", "--out", "c.toml", "--report",
                                 "{o}"),
            "tolerance": ("tolerance", "--spec", "tol.toml", "--quiet", "--out", "{o}"),
            "calibration-poses": ("calibration-poses", *CHEAP_POSES, "--out", "{o}"),
            "pareto": ("pareto", *CHEAP_PARETO, "--out", "{o}"),
            "payload": ("payload", *CHEAP_PAYLOAD, "--out", "{o}")}
    for argv in outs.values():
        for target in ("", "nofolder/x.out", ".", "/proc/x.out", "poses.csv/x"):
            add(*(a.replace("{o}", target) for a in argv))
    return out


def prepared_inputs() -> dict[str, bytes]:
    """Valid inputs of the later commands, made once: the standard cycle's trajectory file
    (``hybrid5 topp --cycle``), tracker measurements of a simulated as-built robot, a small
    tolerance spec; and the cycle file cut in the middle of a line."""
    import numpy as np
    from typer.testing import CliRunner

    from hybrid5.kinematics import Design, Robot
    from hybrid5.optim.calibration.poses import candidate_joints
    from hybrid5.studies.calibration import (
        measurement_csv,
        simulate_as_built,
        simulate_measurements,
    )
    from hybrid5.studies.cli import app

    with tempfile.TemporaryDirectory(prefix="hybrid5-fuzz-inputs-") as tmp:
        cycle = Path(tmp) / "cycle.csv"
        done = CliRunner().invoke(app, ["topp", "--cycle", "--out", str(cycle)])
        if done.exit_code != 0:
            raise RuntimeError(f"hybrid5 topp --cycle failed: {done.output}")
        cycle_bytes = cycle.read_bytes()
    design = Design.load("wu2017")
    rng = np.random.default_rng(1)
    truth = simulate_as_built(design, rng)
    joints = candidate_joints(Robot(design), 40, rng)
    meas = measurement_csv(joints, simulate_measurements(truth, joints, 1e-5, rng))
    spec = ("samples = 20\n[tolerances]\nL2 = 1e-3\n[grid]\nx = [-0.1, 0.1, 2]\n"
            "y = [-0.1, 0.1, 2]\nz = [-0.9, -0.9, 1]\n")
    return {"cycle.csv": cycle_bytes, "truncated_cycle.csv": cycle_bytes[:len(cycle_bytes) // 2],
            "meas.csv": meas.encode(), "tol.toml": spec.encode()}


WORKER = r"""
import json, os, sys, tempfile, traceback
os.environ.setdefault("MPLBACKEND", "Agg")
from typer.testing import CliRunner
from hybrid5.studies.cli import app
runner = CliRunner()
for line in sys.stdin:
    case = json.loads(line)
    os.chdir(case["cwd"])
    result = runner.invoke(app, case["argv"], catch_exceptions=True)
    exc = result.exception
    tb = None
    if exc is not None and not isinstance(exc, SystemExit):
        tb = "".join(traceback.format_exception(exc))[-1500:]
    print(json.dumps({"code": result.exit_code, "output": result.output[-2000:],
                      "traceback": tb}), flush=True)
"""


class Worker:
    """A Python process running invocations one by one (kept between cases)."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)

    def run(self, argv: list[str], cwd: str, timeout: float) -> dict | None:
        """The result record, or None after ``timeout`` seconds (the worker is then killed)."""
        import selectors

        self.proc.stdin.write(json.dumps({"argv": argv, "cwd": cwd}) + "\n")
        self.proc.stdin.flush()
        selector = selectors.DefaultSelector()
        selector.register(self.proc.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not selector.select(left):
                self.close(kill=True)
                return None
            line = self.proc.stdout.readline()
            if not line:  # the worker died (a crash in C code)
                self.close(kill=True)
                return {"code": -1, "output": "", "traceback": "worker process died"}
            if line.startswith("{"):
                return json.loads(line)

    def close(self, kill: bool = False) -> None:
        if kill:
            self.proc.kill()
        else:
            self.proc.stdin.close()
        self.proc.wait()


def judge(result: dict | None, folder: Path, before: set[str]) -> list[str]:
    """The findings of one invocation (empty when it kept the contract)."""
    if result is None:
        return ["timeout"]
    found = []
    if result["traceback"]:
        found.append("traceback: " + result["traceback"].strip().splitlines()[-1])
    elif result["code"] not in ALLOWED_CODES:
        found.append(f"exit code {result['code']}")
    if "np.float" in result["output"] or "np.int" in result["output"]:
        found.append("numpy repr in a message")
    left = {str(p.relative_to(folder)) for p in folder.rglob("*")} - before
    if result["code"] != 0 and left:
        found.append(f"exit {result['code']} but left {sorted(left)[:4]}")
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", help="Comma-separated commands to fuzz (default: all).")
    parser.add_argument("--timeout", type=float, default=90.0, help="Seconds per invocation.")
    parser.add_argument("--list", action="store_true", help="Print the invocations and stop.")
    parser.add_argument("--start", type=int, default=1,
                        help="Begin at this invocation (1-based, of the whole list).")
    parser.add_argument("--json", type=Path, help="Also write the findings to this JSON file.")
    args = parser.parse_args(argv)
    from hybrid5.kinematics import Design

    base = Design.load("wu2017").to_toml()
    designs = design_variants(base)
    todo = list(enumerate(cases(base), 1))[args.start - 1:]
    if args.only:
        keep = set(args.only.split(","))
        todo = [c for c in todo if c[1][0] in keep]
    if args.list:
        for n, (_, argv_) in todo:
            print(f"[{n}] hybrid5 " + " ".join(repr(a) if not a or " " in a else a for a in argv_))
        print(f"{len(todo)} invocations")
        return 0
    designs.update(prepared_inputs())
    worker, findings, per_command = Worker(), [], {}
    start = time.perf_counter()
    for n, (command, argv_) in todo:
        with tempfile.TemporaryDirectory(prefix="hybrid5-fuzz-") as tmp:
            folder = Path(tmp)
            for name, text in INPUTS.items():
                (folder / name).write_text(text)
            for name, data in designs.items():
                (folder / name).write_bytes(data)
            before = {str(p.relative_to(folder)) for p in folder.rglob("*")}
            if worker.proc.poll() is not None:
                worker = Worker()
            result = judge(worker.run(argv_, tmp, args.timeout), folder, before)
            if worker.proc.poll() is not None:
                worker = Worker()
        per_command.setdefault(command, [0, 0])
        per_command[command][0] += 1
        if result:
            per_command[command][1] += 1
            line = "hybrid5 " + " ".join(repr(a) if not a or " " in a else a for a in argv_)
            findings.append({"command": command, "argv": argv_, "findings": result})
            print(f"[{n}] {line}: {'; '.join(result)}", flush=True)
    worker.close()
    print(f"\n{len(todo)} invocations in {time.perf_counter() - start:.0f} s, "
          f"{len(findings)} not clean")
    for command, (total, bad) in sorted(per_command.items()):
        print(f"  {command:<11} {total:4d} invocations, {bad:3d} not clean")
    if args.json:
        args.json.write_text(json.dumps(findings, indent=1))
    return 1 if findings else 0


if __name__ == "__main__":
    os.environ.setdefault("MPLBACKEND", "Agg")
    sys.exit(main())
