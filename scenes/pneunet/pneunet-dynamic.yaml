# SoftRobots PneuNet (coarse tutorial mesh) inflated to 100 kPa at once and followed in time, as
# SOFA's EulerImplicitSolver does (../shared SOFA v25.06 run pneunet_p1p0: dt 0.01, Rayleigh 0.1 /
# 0.1, UniformMass 0.04, pressure value 1 at dt 0.01 = 100 kPa, 1500 steps). The effector is node 30
# (0-based, file order), whose history SOFA recorded.
# Units mm, kg, s (forces mN, moduli and pressures kPa).
units: mm-kg-s
mesh: pneunetCutCoarse.vtk
material: {youngModulus: 500, poissonRatio: 0.3, totalMass: 0.04}
materials:
  - {box: [-100, 22.5, -8, -19, 28, 8], youngModulus: 1500, poissonRatio: 0.3, add: true}
gravity: [-9810, 0, 0]
fixed:
  - box: [-10, 0, -20, 0, 30, 20]
formulation: corotational
method: large
actuators:
  - name: cavity
    type: cavity
    surface: pneunetCavityCut.stl
    valueType: pressure
    value: 100
effectors:
  - {name: node30, point: [-115, 30, 0]}
task: dynamic
dynamic: {dt: 0.01, steps: 1500, rayleighStiffness: 0.1, rayleighMass: 0.1}
solver: {linear: cholmod, tolerance: 1.0e-10}
