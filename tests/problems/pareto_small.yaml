# The shipped workspace hexapod on 8 poses (a 2 x 2 x 2 grid) with a load, for the Pareto
# front's tests (tests/oracles/test_pareto.py): precision and driving force pull the base
# spacing apart (0.41 rad against its lower bound 0.15 on the 100-pose workspace).
extends: ../../problems/hexapod_workspace.yaml
name: pareto_small
workspace:
  grid: {x: [-0.2, 0.2, 2], y: [-0.2, 0.2, 2], z: [1.0, 1.3, 2]}
  euler: [0, 0, 0]
load: {force: [0.3, 0.0, -1.0], moment: [0.0, 0.1, 0.0]}
