r"""Stand-alone C code of one design: ``ik``, ``fk``, ``jacobian``, ``inverse_dynamics``,
``mass_matrix`` and ``gravity``.

The C comes from CasADi's code generator applied to the very expressions the toolkit evaluates
(:class:`~hybrid5.kinematics.robot.SymbolicKinematics`,
:class:`~hybrid5.kinematics.dynamics.SymbolicDynamics`, the reachability margins of
:func:`~hybrid5.kinematics.robot.reachability_margins`): there is no second copy of a formula.
The design's numbers are baked in as constants. A short hand-written wrapper gives each function
a plain C signature with fixed-size arrays (see :data:`HEADER`); ``ik`` returns a status code
instead of silently returning NaN for an unreachable pose.

:func:`export` writes ``hybrid5.h``, ``hybrid5.c``, a ``Makefile`` (``cc -O2 -shared -fPIC``)
and the design's TOML into a fresh folder, atomically.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import casadi as ca

from .constants import LIMIT_TOLERANCE
from .design import Design
from .dynamics import Dynamics
from .errors import InvalidInputError
from .robot import Robot, reachability_margins

__all__ = ["FUNCTIONS", "c_functions", "export", "sources"]

#: The C functions, in the order of the header.
FUNCTIONS = ("ik", "fk", "jacobian", "inverse_dynamics", "mass_matrix", "gravity")

_PREFIX = "hybrid5_casadi_"

HEADER = """\
/* hybrid5: C kinematics and dynamics of design "{name}" (generated, do not edit).
 *
 * Design SHA-256 {digest}; CasADi {casadi}. Every number of the design is a constant here.
 * Units: SI. Lengths m, angles rad, time s, torques N*m (joint side), inertia kg*m^2.
 * Arrays are plain C arrays of doubles; matrices are row-major (M[5*r + c] = M_rc).
 *   pose  X = (x, y, z, alpha, beta): tool tip (m), swing and roll (rad)
 *   joints q = (theta1, theta2, theta3, alpha, beta) (rad); qd (rad/s), qdd (rad/s^2)
 * Elbow-out branch (the conventions' branch). Each function is reentrant (work on the stack)
 * and returns 0 on success.
 */
#ifndef HYBRID5_{guard}_H
#define HYBRID5_{guard}_H

#ifdef __cplusplus
extern "C" {{
#endif

/* Reason codes of ik (status = 10 * arm + reason; arm 1..3, or 0 for the wrist):
 * 1 forearm cannot close the loop, 2 drive angle below theta_min, 3 above theta_max,
 * 4 forearm lean beyond the ball-joint cone, 5 swing below alpha_min, 6 above alpha_max. */
#define HYBRID5_ASSEMBLY 1
#define HYBRID5_DRIVE_MIN 2
#define HYBRID5_DRIVE_MAX 3
#define HYBRID5_CONE 4
#define HYBRID5_SWING_MIN 5
#define HYBRID5_SWING_MAX 6

/* Inverse kinematics: q[5] of pose[5]. Returns 0 when reachable (every joint limit checked,
 * tolerance {tol:g}), else 10 * arm + reason of the first failing condition (q then holds what
 * the formulas give, possibly NaN: do not use it). */
int ik(const double pose[5], double q[5]);

/* Forward kinematics: pose[5] of q[5]. Returns 0, or HYBRID5_ASSEMBLY when the delta does
 * not assemble (pose then NaN). Limits and branch are not checked here. */
int fk(const double q[5], double pose[5]);

/* Pose-rate Jacobian dX/dq (5 x 5, row-major: J[5*r + c] = dX_r/dq_c). */
int jacobian(const double q[5], double J[25]);

/* Inverse dynamics tau = M(q) qdd + h(q, qd) + g(q) + friction(qd), joint side (N*m). */
int inverse_dynamics(const double q[5], const double qd[5], const double qdd[5],
                     double tau[5]);

/* Joint-space mass matrix M(q) (kg*m^2, 5 x 5, row-major, symmetric positive definite). */
int mass_matrix(const double q[5], double M[25]);

/* Gravity torques g(q) = dV/dq (N*m): what the drives supply to hold the robot at rest. */
int gravity(const double q[5], double g[5]);

#ifdef __cplusplus
}}
#endif

#endif
"""

MAKEFILE = """\
# Builds libhybrid5.so from the generated C (any C99 compiler: make CC=clang).
CC ?= cc
CFLAGS ?= -O2
LIB = libhybrid5.so

$(LIB): hybrid5.c hybrid5.h
\t$(CC) $(CFLAGS) -shared -fPIC -o $(LIB) hybrid5.c -lm

clean:
\trm -f $(LIB)

.PHONY: clean
"""


def _status(margins, labels):
    """``10 * arm + reason`` of the first margin below ``-LIMIT_TOLERANCE`` (or NaN), else 0."""
    status = ca.SX(0.0)
    for margin, (arm, reason) in reversed(list(zip(margins, labels, strict=True))):
        status = ca.if_else(margin >= -LIMIT_TOLERANCE, status, 10 * arm + int(reason))
    return status


def c_functions(design: Design) -> dict[str, ca.Function]:
    """The six CasADi functions of :data:`FUNCTIONS` for ``design``, with the C layouts.

    ``ik``: ``X -> (q, status)``; ``fk``: ``q -> X``; ``jacobian``: ``q -> vec(J^T)`` (row-major
    ``J``); ``inverse_dynamics``: ``(q, qd, qdd) -> tau`` with the design's friction
    :math:`f_v\\dot q + f_c\\,\\mathrm{sign}(\\dot q)` (as :meth:`Dynamics.inverse_dynamics`);
    ``mass_matrix``: ``q -> vec(M^T)``; ``gravity``: ``q -> g``.
    """
    robot = Robot(design)
    kin = robot.symbolic
    dyn = Dynamics(robot, jit=False).symbolic
    X, q, qd, qdd = (ca.SX.sym(n, 5) for n in ("X", "q", "qd", "qdd"))
    zero = (0.0, 0.0, 0.0)
    _, labels = reachability_margins(zero, zero, zero, 0.0, design.limits, 1.0)  # the order
    margins = kin.margins(X)
    margins = [margins[k] for k in range(margins.shape[0])]
    drives = design.drives
    friction = (ca.DM(drives.viscous_friction) * qd
                + ca.DM(drives.coulomb_friction) * ca.sign(qd))
    built = {
        "ik": ([X], [kin.ik(X), _status(margins, labels)]),
        "fk": ([q], [kin.fk(q)]),
        "jacobian": ([q], [ca.vec(kin.tool_jacobian(q).T)]),
        "inverse_dynamics": ([q, qd, qdd], [dyn.inverse_dynamics(q, qd, qdd) + friction]),
        "mass_matrix": ([q], [ca.vec(dyn.mass_matrix(q).T)]),
        "gravity": ([q], [dyn.gravity(q)]),
    }
    return {name: ca.Function(_PREFIX + name, ins, [ca.densify(o) for o in outs], {"cse": True})
            for name, (ins, outs) in built.items()}


def _wrapper(name: str, function: ca.Function) -> str:
    """The plain C function ``name`` around the CasADi-generated one (work arrays on the stack)."""
    params = {
        "ik": "const double pose[5], double q[5]",
        "fk": "const double q[5], double pose[5]",
        "jacobian": "const double q[5], double J[25]",
        "inverse_dynamics": "const double q[5], const double qd[5], const double qdd[5], "
                            "double tau[5]",
        "mass_matrix": "const double q[5], double M[25]",
        "gravity": "const double q[5], double g[5]",
    }[name]
    names = [p.split()[-1].split("[")[0] for p in params.split(", ")]
    ins, outs = names[:function.n_in()], names[function.n_in():]
    lines = [f"int {name}({params}) {{",
             f"  const double* arg[{function.sz_arg() + 1}];",
             f"  double* res[{function.sz_res() + 1}];",
             f"  long long int iw[{function.sz_iw() + 1}];",
             f"  double w[{function.sz_w() + 1}];"]
    if name == "ik":
        lines.append("  double status = 0.0;")
    lines += [f"  arg[{k}] = {v};" for k, v in enumerate(ins)]
    lines += [f"  res[{k}] = {v};" for k, v in enumerate(outs)]
    if name == "ik":
        lines.append("  res[1] = &status;")
    lines.append(f"  if ({_PREFIX}{name}(arg, res, iw, w, 0)) return -1;")
    if name == "ik":
        lines.append("  return (int)status;")
    elif name == "fk":
        lines += ["  for (int k = 0; k < 5; ++k)",
                  "    if (pose[k] != pose[k]) return HYBRID5_ASSEMBLY;  /* NaN */",
                  "  return 0;"]
    else:
        lines.append("  return 0;")
    return "\n".join(lines) + "\n}\n"


def sources(design: Design) -> dict[str, str]:
    """File name -> text of the C sources of ``design`` (``hybrid5.h``, ``hybrid5.c``,
    ``Makefile``, ``design.toml``)."""
    functions = c_functions(design)
    gen = ca.CodeGenerator("hybrid5.c", {"with_header": False, "casadi_real": "double",
                                         "casadi_int": "long long int"})
    for name in FUNCTIONS:
        gen.add(functions[name])
    guard = "".join(ch if ch.isalnum() else "_" for ch in design.name.upper())
    header = HEADER.format(name=design.name, digest=design.digest, casadi=ca.__version__,
                           guard=guard, tol=LIMIT_TOLERANCE)
    wrappers = "\n".join(_wrapper(name, functions[name]) for name in FUNCTIONS)
    body = (f"/* hybrid5: generated C of design {design.name!r}, see hybrid5.h */\n"
            + gen.dump() + '\n/* --- the plain C interface (hybrid5.h) --- */\n'
            + '#include "hybrid5.h"\n\n' + wrappers)
    return {"hybrid5.h": header, "hybrid5.c": body, "Makefile": MAKEFILE,
            "design.toml": design.to_toml()}


def check_output_folder(out: str | Path, *, force: bool = False) -> Path:
    """Validate an output folder before any work: its parent must exist, and ``out`` must not
    exist unless ``force`` (and then be a folder).

    Raises
    ------
    InvalidInputError
        Naming the folder and what is wrong with it.
    """
    out = Path(out)
    if not out.parent.is_dir():
        raise InvalidInputError(f"--out {str(out)!r}: the parent folder {str(out.parent)!r} "
                                "does not exist")
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"--out {str(out)!r}: exists and is not a folder")
    if out.exists() and not force:
        raise InvalidInputError(f"--out {str(out)!r}: the folder exists; give a fresh folder "
                                "or --force to replace it")
    return out


def export(design: Design, out: str | Path, *, force: bool = False) -> list[Path]:
    """Write the C sources of ``design`` (:func:`sources`) to the folder ``out``, atomically.

    Everything is written to a temporary folder beside ``out``, which is then renamed to
    ``out``; with ``force`` an existing ``out`` is replaced only once the new folder is
    complete. Returns the written files.

    Raises
    ------
    InvalidInputError
        See :func:`check_output_folder` (checked before any work).
    """
    out = check_output_folder(out, force=force)
    texts = sources(design)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    umask = os.umask(0o022)
    os.umask(umask)
    try:
        tmp.chmod(0o777 & ~umask)  # a folder as mkdir makes it, not mkdtemp's 0o700
        for name, text in texts.items():
            (tmp / name).write_text(text)
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            os.replace(out, old / out.name)
            os.replace(tmp, out)
            shutil.rmtree(old)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return [out / name for name in texts]
