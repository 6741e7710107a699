"""Numerical tolerances of the kinematics layer, in one place."""

#: Slack on every reachability margin (rad for angle limits, dimensionless otherwise). A joint
#: vector exactly on a limit maps to a pose whose inverse kinematics lands within a few ulps of
#: that limit; this slack keeps ``ik(fk(q)) = q`` on the boundary without admitting anything
#: measurably outside it.
LIMIT_TOLERANCE = 1e-12
