"""``hybrid5 payload``: the standard-cycle time against the payload (:mod:`hybrid5.studies.payload`).

This module parses options, prints the curve and writes the files.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from hybrid5.optim.paths import CYCLE_CENTRE

from . import app
from .common import exit_on_error, help_text, made_folder, number, working


@app.command("payload", help=help_text("""
    Standard-cycle time against the payload at the tool tip, from 0 to just below the largest
    payload the drives can hold still along the move (the binding joint and point are named):
    torque-only (TOPP-RA) and, when the design gives max_jerk, jerk-limited. The cycle is the
    round trip plus a dwell at pick and at place (2T + 2 dwell); picks per minute are 60 / cycle.

    Writes DIR/payload.nc, DIR/payload.csv and DIR/payload.png.
    """))
def payload(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="Output folder (created).")],
    design: Annotated[str, typer.Option("--design", metavar="NAME|PATH")] = "wu2017",
    center: Annotated[tuple[float, float, float], typer.Option(
        "--center", parser=number(-10.0, 10.0, "m"), help="Cycle centre (m).")] = CYCLE_CENTRE,
    dwell: Annotated[float, typer.Option("--dwell", parser=number(0.0, 3600.0, "s"),
                                         help="Dwell at pick and at place (s).")] = 0.05,
    masses: Annotated[int, typer.Option("--masses", parser=number(1, 1000, integer=True),
                                        help="Payload masses of the curve.")] = 12,
    gridpoints: Annotated[int, typer.Option("--gridpoints", parser=number(2, 10**5, integer=True),
                                            help="TOPP gridpoints.")] = 300,
    no_jerk: Annotated[bool, typer.Option("--no-jerk", help="Torque-only curve only.")] = False,
) -> None:
    from hybrid5.kinematics.files import atomic_path, save_figure
    from hybrid5.studies import payload as pl

    with exit_on_error("payload"):
        config = pl.PayloadConfig(design=design, centre=tuple(center), dwell=dwell,
                                  n_masses=masses, n_gridpoints=gridpoints,
                                  jerk=False if no_jerk else None)
        with made_folder(out), working(f"payload: {masses} payload masses on {gridpoints} "
                                       "gridpoints"):
            ds = pl.payload_curve(config)
        with atomic_path(out / "payload.nc") as tmp:
            ds.to_netcdf(tmp)
        with atomic_path(out / "payload.csv") as tmp:
            ds.to_dataframe().to_csv(tmp)
        save_figure(pl.plot_payload(ds), out / "payload.png", dpi=110)
        jerk = int(ds.attrs["jerk_limited"])
        typer.echo(f"{'payload (kg)':>12}  {'cycle (ms)':>10}  {'picks/min':>9}"
                   + (f"  {'jerk cycle (ms)':>15}" if jerk else ""))
        for k, m in enumerate(ds["payload"].values):
            line = (f"{m:12.3f}  {1e3 * ds['cycle'].values[k]:10.1f}  "
                    f"{ds['picks_per_minute'].values[k]:9.1f}")
            if jerk:
                line += f"  {1e3 * ds['cycle_jerk'].values[k]:15.1f}"
            typer.echo(line)
        typer.echo(f"largest payload {ds.attrs['limit_explained']}")
        typer.echo(f"wrote {out / 'payload.nc'}, {out / 'payload.csv'}, {out / 'payload.png'}")
