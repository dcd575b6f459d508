actuators:
- maxPressure: 150
  minPressure: 0
  name: cavity
  surface: ../../../scenes/pneunet/pneunetCavityCut.stl
  type: cavity
  value: 100
  valueType: pressure
fixed:
- box:
  - -10
  - 0
  - -20
  - 0
  - 30
  - 20
formulation: corotational
gravity:
- -9810
- 0
- 0
material:
  model: neoHookean
  poissonRatio: 0.3
  totalMass: 0.04
  youngModulus: 500
materials:
- add: true
  box:
  - -100
  - 22.5
  - -8
  - -19
  - 28
  - 8
  model: neoHookean
  poissonRatio: 0.3
  youngModulus: 1500
mesh: ../../../scenes/pneunet/pneunetCutCoarse.vtk
method: large
mode: converged
solver:
  linear: cholmod
  maxIterations: 200
  tolerance: 1.0e-10
task: forward
units: mm-kg-s
