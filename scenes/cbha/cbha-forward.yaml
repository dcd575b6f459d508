units: mm-kg-s
mesh: cbha.msh
material: {youngModulus: 100, poissonRatio: 0.45, massDensity: 1.1e-6}
gravity: [0, 0, -9810]
fixed:
  - box: [-51, -51, -0.01, 51, 51, 0.01]
formulation: corotational
method: polar
actuators:
  - {name: chamber_1a, type: cavity, surface: chamber_1a.stl, valueType: pressure, value: 50}
  - {name: chamber_1b, type: cavity, surface: chamber_1b.stl, valueType: pressure, value: 0}
  - {name: chamber_1c, type: cavity, surface: chamber_1c.stl, valueType: pressure, value: 0}
  - {name: chamber_2a, type: cavity, surface: chamber_2a.stl, valueType: pressure, value: 0}
  - {name: chamber_2b, type: cavity, surface: chamber_2b.stl, valueType: pressure, value: 0}
  - {name: chamber_2c, type: cavity, surface: chamber_2c.stl, valueType: pressure, value: 0}
effectors:
  - {name: tip, point: [0, 0, 206]}
task: forward
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 200, loadIncrements: 10}
