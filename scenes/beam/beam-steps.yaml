# A soft silicone-like cantilever (100 x 10 x 10 mm, SI units) clamped at x = 0 and bending
# under its own weight: the tip sags about a third of its length, so the corotational
# formulation matters (the linear one overestimates the sag and stretches the beam).
units: SI
mesh: beam.msh                       # 40 x 4 x 4 cells, 6 tetrahedra each (tendril mesh box)
material: {youngModulus: 5.0e5, poissonRatio: 0.45, massDensity: 1100}
gravity: [0, 0, -9.81]
fixed:
  - box: [-0.001, -0.001, -0.001, 0.0001, 0.011, 0.011]
formulation: corotational
method: polar
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 50, loadIncrements: 1}
task: static
mode: steps
steps: 5
