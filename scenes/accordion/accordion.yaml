# SoftRobots accordion "Springy" (examples/component/controller/CommunicationController/modules/
# accordion3.py, SoftRobots 69d2b7bb): a bellows with one pneumatic cavity and three cables, here as
# the inverse task of SimulationInverse_Sender.py. Values from ../shared SCENE.md (part A).
# Units cm, kg, s (gravity -981, the robot is 5 tall).
units: cm-kg-s
mesh: Springy.vtk             # legacy VTK, binary; only the tetrahedra are read
material: {youngModulus: 500, poissonRatio: 0.3, totalMass: 0.030}
gravity: [0, 0, -981]         # along the axis
fixed:
  # SOFA box x,y[-2, 2] z[0, 0.5], 267 nodes per SCENE.md (springs 1e12). The file stores the z = 0
  # and z = 0.5 layers as 0 +- 1e-15 and 0.5 +- 1e-15, so an exact box keeps only 190 nodes; the
  # 1e-6 margins take both whole layers (267).
  - box: [-2, -2, -1.0e-6, 2, 2, 0.500001]
formulation: corotational
method: large                 # SOFA's TetrahedronFEMForceField default
# accordion3 sets no limits; Tendril's defaults apply: cavity pressure >= 0, cables tension-only.
actuators:
  - {name: cavity, type: cavity, surface: Springy_Cavity.stl}
  - {name: cable1, type: cable, pullPoint: [1.5, 0, 0],
     points: [[1.5, 0, 0.5], [1.5, 0, 1.5], [1.5, 0, 2.5], [1.5, 0, 3.5], [1.5, 0, 4.5]]}
  - {name: cable2, type: cable, pullPoint: [0, -1.5, 0],
     points: [[0, -1.5, 0.5], [0, -1.5, 1.5], [0, -1.5, 2.5], [0, -1.5, 3.5], [0, -1.5, 4.5]]}
  - {name: cable3, type: cable, pullPoint: [-1.5, 0, 0],
     points: [[-1.5, 0, 0.5], [-1.5, 0, 1.5], [-1.5, 0, 2.5], [-1.5, 0, 3.5], [-1.5, 0, 4.5]]}
effectors:
  - name: top
    point: [0, 0, 5]            # top centre (the sender's goal starts at (0, 0, 8))
    # goals chosen here: under its weight the top rests near (-0.12, -0.01, 4.89) (a static run);
    # first back on the axis and 2 mm up (cavity + cable1), then 3 mm towards +x (cable1). y -0.05:
    # only cable2 (at -y) acts along y, and tension-only cables cannot push the top to +y
    trajectory: [[0, -0.05, 5.1], [0.3, -0.05, 5.1]]
# the sender sets epsilon 0.1: with it the top stops ~1.5 mm short (energy/accuracy trade-off);
# epsilon 0 tracks the goals exactly here
epsilon: 0
task: inverse
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 200}
