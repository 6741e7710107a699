"""The report's design section: honest optima (active bounds with their prices), the co-design's
own design file, the payload curve and (full report) a short Pareto front.

Quick mode keeps it cheap: the kinematic optimum's prices, the co-design on a coarse grid (one
centre), the torque-only payload curve on a few masses; the full report solves the co-design on
the default grid, adds the jerk-limited payload curve and an 8-level front of cycle time against
the prescribed-cylinder radius (no population cross-check: that is ``hybrid5 pareto``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hybrid5.kinematics import Design

from .report_base import Numbers, ReportConfig, Section
from .report_base import table as markdown_table

__all__ = ["DesignNumbers", "section_design"]


@dataclass(frozen=True)
class DesignNumbers(Numbers):
    """The design section's numbers.

    Attributes
    ----------
    kinematic_active : tuple of str
        Active bounds and constraints of the kinematic optimum (min L1 + L2).
    codesign_cycle_time_s : float
        The co-design optimum's cycle time by the verified TOPP (s), which
        ``hybrid5 topp --cycle --design codesign_design.toml`` reproduces at each centre.
    codesign_nlp_cycle_time_s : float
        The NLP's own time (s).
    codesign_active : tuple of str
        Active bounds, constraints and motion limits of the co-design.
    codesign_active_bounds : tuple of str
        The active design-variable bounds among them (empty: the optimum is interior).
    codesign_values : dict of str to float
    payload_max_kg : float
        Largest payload along the standard cycle (kg).
    payload_binding : str
        What binds there.
    front_points : int
        Non-dominated designs of the short front (0 in quick mode).
    """

    kinematic_active: tuple[str, ...]
    codesign_cycle_time_s: float
    codesign_nlp_cycle_time_s: float
    codesign_active: tuple[str, ...]
    codesign_active_bounds: tuple[str, ...]
    codesign_values: dict[str, float]
    payload_max_kg: float
    payload_binding: str
    front_points: int

    def as_dict(self) -> dict[str, Any]:
        return {"kinematic_active": list(self.kinematic_active),
                "codesign_cycle_time_s": self.codesign_cycle_time_s,
                "codesign_nlp_cycle_time_s": self.codesign_nlp_cycle_time_s,
                "codesign_active": list(self.codesign_active),
                "codesign_active_bounds": list(self.codesign_active_bounds),
                "codesign_values": dict(self.codesign_values),
                "payload_max_kg": self.payload_max_kg, "payload_binding": self.payload_binding,
                "front_points": self.front_points}


def _price_rows(multipliers) -> list[list[str]]:
    return [[p.name, f"{p.value:.6g}", p.unit, f"{p.sensitivity:+.4g}"] for p in multipliers.active]


def section_design(config: ReportConfig) -> Section:
    from matplotlib.figure import Figure

    from hybrid5.optim import synthesis as sy
    from hybrid5.optim.synthesis import pareto as pf

    from .payload import PayloadConfig, payload_curve, plot_payload

    base = Design.load(config.design)
    cylinder = sy.PrescribedCylinder(0.3, 0.2, -0.70)
    kin = sy.solve_kinematic(sy.KinematicProblem(base, cylinder, k_min=0.3))
    quick = config.quick
    centres = ((0.0, 0.0, -0.8125),) if quick else None
    problem = sy.CycleProblem(base, cylinder, k_min=0.3, centres=centres,
                              n_gridpoints=20 if quick else sy.CYCLE_GRIDPOINTS)
    cyc = sy.solve_cycle(problem)
    check = sy.cycle_check(cyc.design, problem.centres)
    design = sy.design_with(base, cyc.values, name=f"{base.name}-codesign")
    bounds = tuple(p.name for p in cyc.multipliers.active if p.kind == "bound")
    payload = payload_curve(PayloadConfig(design=config.design, n_masses=5 if quick else 10,
                                          n_gridpoints=100 if quick else 300,
                                          jerk=False if quick else None))
    figures = {"design_payload": plot_payload(payload)}
    front_text, n_front = "", 0
    if not quick:
        levels = [0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55]
        chain = pf.epsilon_chain(problem, "workspace_radius", levels)
        ok = [p for p in chain if p.success]
        n_front = len(ok)
        fig = Figure(figsize=(7.5, 4.2), layout="constrained")
        ax = fig.add_subplot(1, 1, 1)
        ax.plot([p.radius for p in ok], [1e3 * p.cycle_time for p in ok], "o-",
                label="IPOPT epsilon-constraint front (NLP time)")
        ax.plot([cylinder.radius], [1e3 * cyc.cycle_time], "*", ms=14, label="co-design optimum")
        ax.set_xlabel("prescribed-cylinder radius (m)")
        ax.set_ylabel("standard-cycle time (ms)")
        ax.set_title("Cycle time against the workspace it must reach", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
        figures["design_front"] = fig
        front_text = (f"\n**Pareto front** (cycle time against the prescribed cylinder's radius, "
                      f"{n_front} of {len(levels)} levels solved, warm-started along the front): "
                      f"from {1e3 * ok[0].cycle_time:.1f} ms at {ok[0].radius:.2f} m to "
                      f"{1e3 * ok[-1].cycle_time:.1f} ms at {ok[-1].radius:.2f} m. The full "
                      "front with its NSGA-II cross-check is `hybrid5 pareto` "
                      "(docs/pareto.md).\n") if ok else "\n**Pareto front**: no level solved.\n"
    at = payload.attrs
    values = ", ".join(f"{k} = {cyc.values[k]:.4g}" for k in problem.vary)
    kin_table = markdown_table(["active bound or constraint", "value", "unit",
                                "d(L1 + L2)/d(limit) (m per unit)"], _price_rows(kin.multipliers))
    cyc_table = markdown_table(["active bound, constraint or limit", "value", "unit",
                                "d(cycle time)/d(limit) (s per unit)"],
                               _price_rows(cyc.multipliers))
    text = f"""\
**Honest optima.** Every synthesis result names its active bounds and constraints with their
price, IPOPT's multiplier in the problem's units (d objective / d limit; for a motion limit, per
+100 % of the drive's torque or speed). Kinematic optimum (min L1 + L2 = {kin.objective:.4f} m):

{kin_table}

Co-design ({len(problem.centres)} centre(s), {problem.n_gridpoints} gridpoints per centre):
{values}; NLP {cyc.cycle_time:.6f} s, verified TOPP {check.cycle_time:.6f} s.
Active design bounds: {", ".join(bounds) or "none: the optimum is interior to the default box"}.

{cyc_table}

The design file of this optimum is `codesign_design.toml` (below): `hybrid5 topp --cycle
--design codesign_design.toml --center X Y Z` gives half of the verified cycle time at each
centre.

**Payload curve** (standard cycle at {tuple(at["centre"])} m, cycle = 2T + 2 x
{1e3 * at["dwell_s"]:g} ms dwell): {1e3 * payload["cycle"].values[0]:.0f} ms empty,
{1e3 * payload["cycle"].values[-1]:.0f} ms at {at["last_payload_kg"]:.3g} kg. The largest payload
is {at["limit_explained"]}; the cycle time grows without bound towards it.
{front_text}"""
    numbers = DesignNumbers(
        kinematic_active=tuple(p.name for p in kin.multipliers.active),
        codesign_cycle_time_s=check.cycle_time, codesign_nlp_cycle_time_s=cyc.cycle_time,
        codesign_active=tuple(p.name for p in cyc.multipliers.active),
        codesign_active_bounds=bounds, codesign_values=dict(cyc.values),
        payload_max_kg=float(at["limit_mass"]), payload_binding=at["limit_explained"],
        front_points=n_front)
    return Section("design", "Design trade-offs: active bounds, payload, Pareto front", text,
                   figures, {"codesign_design": design, "design_payload": payload}, numbers)
