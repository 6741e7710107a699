# Robustness suite of hybrid5.optim.topp, run by tests/test_topp.py over every listed grid size.
# Each case: a path (kind: cycle | waypoints), optional design overrides, optional limits beyond
# the design's torque and speed limits, optional explicit grid tweaks, and the expectation:
#   feasible  -> topp must succeed and pass its check between gridpoints (<= 1 % over a limit);
#   infeasible -> topp (or building the joint path) must raise InfeasibleError whose `which`
#                 contains the given text.
# Units: SI (m, rad, m/s).

cases:
  - name: standard cycle
    path: {kind: cycle}
    grids: [50, 100, 200, 400, 1000, 2000]
    expect: feasible

  - name: standard cycle off centre
    path: {kind: cycle, centre: [0.1, -0.08, -0.80]}
    grids: [100, 400]
    expect: feasible

  - name: cycle with tool and joint acceleration limits
    path: {kind: cycle}
    limits: {tool_speed: 3.0, tool_acceleration: 60.0, joint_acceleration: [400, 400, 400, 400, 400]}
    grids: [100, 300]
    expect: feasible

  - name: cycle with sharp corners (stops)
    path: {kind: cycle, blend_radius: 0.0}
    grids: [100, 400]
    expect: feasible

  - name: cycle with very tight blends (high curvature)
    path: {kind: cycle, blend_radius: 0.0005}
    grids: [100, 400]
    expect: feasible

  - name: grid with points 1e-9 m from every breakpoint
    path: {kind: cycle}
    grids: [200]
    grid_offsets: [1.0e-9, -1.0e-9]
    expect: feasible

  - name: tiny move (0.1 mm)
    path: {kind: waypoints, poses: [[0.0, 0.0, -0.85, 0.0, 0.0], [0.0001, 0.0, -0.85, 0.0, 0.0]]}
    grids: [50, 200]
    expect: feasible

  - name: pure wrist move
    path: {kind: waypoints, poses: [[0.0, 0.0, -0.85, 0.0, 0.0], [0.0, 0.0, -0.85, 0.5, 1.5]]}
    grids: [50, 200]
    expect: feasible

  - name: near-duplicate waypoints
    path:
      kind: waypoints
      poses: [[-0.1, 0.0, -0.85, 0.0, 0.0], [0.0, 0.05, -0.85, 0.0, 0.0],
              [1.0e-12, 0.05, -0.85, 0.0, 0.0], [0.1, 0.0, -0.85, 0.0, 0.5]]
    grids: [100, 500]
    expect: feasible

  - name: collinear waypoints
    path:
      kind: waypoints
      poses: [[-0.1, 0.0, -0.85, 0.0, 0.0], [0.0, 0.0, -0.85, 0.0, 0.0], [0.1, 0.0, -0.85, 0.0, 0.0]]
    grids: [100]
    expect: feasible

  - name: reversal (the path stops and comes back)
    path:
      kind: waypoints
      poses: [[-0.1, 0.0, -0.85, 0.0, 0.0], [0.1, 0.0, -0.85, 0.0, 0.0], [0.0, 0.0, -0.85, 0.0, 0.0]]
    grids: [100, 400]
    expect: feasible

  - name: zigzag with small blends and swing
    path:
      kind: waypoints
      blend_radius: 0.002
      poses: [[-0.15, -0.1, -0.85, 0.0, 0.0], [-0.1, 0.1, -0.80, 0.3, 0.0], [-0.05, -0.1, -0.85, -0.3, 0.5],
              [0.0, 0.1, -0.80, 0.3, 0.0], [0.05, -0.1, -0.85, 0.0, 1.0]]
    grids: [200, 1000]
    expect: feasible

  - name: payload far too heavy
    path: {kind: cycle}
    design: {body: {payload_mass: 100.0}}
    grids: [100]
    expect: infeasible
    which: joint torque

  - name: path leaving the workspace
    path: {kind: waypoints, poses: [[0.0, 0.0, -0.85, 0.0, 0.0], [0.0, 0.0, -1.4, 0.0, 0.0]]}
    grids: [100]
    expect: infeasible
    which: workspace

  - name: end speed beyond the speed limit
    path: {kind: cycle}
    sd_end: 20.0
    grids: [100]
    expect: infeasible
    which: boundary
