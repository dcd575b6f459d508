# Reachability of the SoftRobots Finger (the inverse test scene's robot): targets for the tip's
# y coordinate on a grid, each solved by the inverse model (the cable tension within its limits:
# tension only, stroke 0-15 mm), warm-started along the grid. Targets the cable cannot re 12.5, 2.5], [-47.5, 12.5, 2.5], [-62.5, 12.5, 2.5], [-77.5, 12.5, 2.5],
             [-83.5, 12.5, 4.5], [-85.5, 12.5, 6.5], [-85.5, 12.5, 8.5], [-83.5, 12.5, 10.5],
             [-77.5, 12.5, 12.5], [-62.5, 12.5, 12.5], [-47.5, 12.5, 12.5], [-32.5, 12.5, 12.5], [-17.5, 12.5, 12.5]]
    minForce: 0
    maxPositiveDisp: 15
effectors:
  - name: tip
    point: [-103, 7.5, 7.5]
    useDirections: [0, 1, 0]
epsilon: 0
task: inverse
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}
lambdaTolerance: 1.0e-10
effectorTolerance: 1.0e-12
sweep:
  kind: reachability
  sampling: grid
  chainLength: 8
  inputs:
    - {target: tip.y, range: [-10, 60], count: 36}
