"""The one-command report: every study of the toolkit, its figures, data and key numbers.

:func:`run_report` runs the studies for a validated :class:`ReportConfig` and returns a
:class:`Report` (sections with their figures, data and typed numbers; no file is touched);
:func:`write_report` writes the figures (PNG), the data (netCDF, CSV, TOML), ``summary.json``
and ``report.md`` into a folder, each file atomically. ``hybrid5 report [--quick] --out
results/`` does both.

Sections, in order (:mod:`.report_sections`): the seed paper redone (:mod:`.paper`), the
standard-cycle time-optimal motion (:mod:`hybrid5.optim.topp`), the price of smoothness (the
jerk-limited cycle against the jerk limit, :mod:`.smoothness`, in :mod:`.report_smoothness`),
both motions executed in MuJoCo under one controller (:mod:`.execution`, in
:mod:`.report_execution`), the simplified dynamics' error
(:mod:`.simplified_dynamics`), the workspace map, calibration and tolerances (in
:mod:`.report_calibration`), the cycle-time map, a free-path minimum-time
motion, a small synthesis and the dynamic identification (:mod:`.identification`, in
:mod:`.report_identification`). A solve that fails raises
:class:`~hybrid5.optim.status.SolverError`; nothing of a failed solve is reported.

``summary.json`` is strict JSON: a number that is not finite (a missing cylinder, an undefined
ratio) is written as ``null`` (:func:`hybrid5.kinematics.files.json_text`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from hybrid5.kinematics import InvalidInputError
from hybrid5.kinematics.files import atomic_path, save_figure, write_json, write_text

from .report_base import Numbers, ReportConfig, Section
from .report_sections import SECTIONS
from .trajectory_file import Trajectory, write_trajectory

__all__ = ["SECTIONS", "Numbers", "Report", "ReportConfig", "Section", "run_report",
           "write_report"]


@dataclass(frozen=True)
class Report:
    """What :func:`run_report` returns.

    Attributes
    ----------
    config : ReportConfig
    sections : tuple of Section
        In the order they ran.
    seconds : float
        Wall time of the whole run (s).
    versions : dict of str to str
        Versions of hybrid5 and its main dependencies.
    """

    config: ReportConfig
    sections: tuple[Section, ...]
    seconds: float
    versions: dict[str, str]


def run_report(config: ReportConfig, *, on_section: Callable[[str, str], None] | None = None,
               only: tuple[str, ...] | None = None) -> Report:
    """Run every section (or those named in ``only``) and return the report's content.

    ``on_section(key, state)`` is called with state ``"start"`` and ``"done"`` (for progress).

    Raises
    ------
    InvalidInputError
        Not a :class:`ReportConfig`, or an unknown section name.
    SolverError
        A study's solve failed (the message says which).
    """
    if not isinstance(config, ReportConfig):
        raise InvalidInputError(f"config: expected a ReportConfig, got {type(config).__name__}")
    keys = tuple(SECTIONS) if only is None else only
    unknown = [k for k in keys if k not in SECTIONS]
    if unknown:
        raise InvalidInputError(f"unknown report section(s) {unknown}; known: {list(SECTIONS)}")
    start = time.perf_counter()
    sections = []
    for key in keys:
        if on_section:
            on_section(key, "start")
        t0 = time.perf_counter()
        section = SECTIONS[key](config)
        section.seconds = time.perf_counter() - t0
        sections.append(section)
        if on_section:
            on_section(key, "done")
    versions = {p: metadata.version(p) for p in ("hybrid5", "numpy", "casadi", "toppra", "mujoco")}
    return Report(config, tuple(sections), time.perf_counter() - start, versions)


def _write_data(name: str, value: Any, out: Path) -> str:
    """Write one data item atomically in its format; return the file name."""
    if hasattr(value, "to_toml"):
        path = write_text(out / f"{name}.toml", value.to_toml())
    elif hasattr(value, "to_netcdf"):
        path = out / f"{name}.nc"
        with atomic_path(path) as tmp:
            value.to_netcdf(tmp)
    elif isinstance(value, Trajectory):
        path = write_trajectory(out / f"{name}.csv", value)
    else:
        path = write_json(out / f"{name}.json", value)
    return path.name


def write_report(report: Report, out: str | Path) -> Path:
    """Write figures, data, ``summary.json`` and ``report.md`` into ``out``; return report.md.

    ``out`` is created if needed; every file is written atomically
    (:func:`hybrid5.kinematics.files.atomic_path`), ``report.md`` last.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# hybrid5 report", "",
             f"Design `{report.config.design}`, {'quick' if report.config.quick else 'full'} run, "
             f"{report.seconds:.1f} s; versions: "
             + ", ".join(f"{k} {v}" for k, v in report.versions.items()) + ".", ""]
    summary: dict[str, Any] = {"config": asdict(report.config), "seconds": report.seconds,
                               "versions": report.versions, "sections": {}}
    for section in report.sections:
        lines += [f"## {section.title}", "", section.text.strip(), ""]
        for name, fig in section.figures.items():
            save_figure(fig, out / f"{name}.png", dpi=110)
            lines += [f"![{name}]({name}.png)", ""]
        files = [_write_data(name, value, out) for name, value in section.data.items()
                 if value is not None]
        if files:
            lines += ["Data: " + ", ".join(f"[{f}]({f})" for f in files) + ".", ""]
        lines += [f"*({section.seconds:.1f} s)*", ""]
        numbers = {} if section.numbers is None else section.numbers.as_dict()
        summary["sections"][section.key] = {"title": section.title, "seconds": section.seconds,
                                            "numbers": numbers}
    write_json(out / "summary.json", summary)
    return write_text(out / "report.md", "\n".join(lines))
