# The Diamond under closed-loop control (docs/control.md, tendril control): its four cables in force
# control (0..3000 mN), a string-length sensor beside each cable (from the base to the cable's
# attachment), gravity. The plant is 20% softer, carries a 30 g payload on the top plate that the
# model does not know, reads its sensors to 0.01 mm, and from period 45 is pushed by 100 mN along
# +x at the top. Targets: a loop through the four tip positions the model reaches with one cable
# at 600 mN and the others at 300 mN.
units: mm-kg-s
mesh: diamond.vtk             # VTK XML despite the extension
transform: {rotation: [90, 0, 0], translation: [0, 0, 35]}   # (x,y,z) -> (x, -z, y+35); base z ~ -37, tip z ~ 125.7
material: {youngModulus: 180, poissonRatio: 0.45, totalMass: 0.5}
gravity: [0, 0, -9810]
fixed:
  - box: [-15, -15, -40, 15, 15, 10]   # 58 nodes
formulation: corotational
method: large                 # SOFA's TetrahedronFEMForceField default
actuators:
  - {name: north, type: cable, pullPoint: [0, 10, 30], points: [[0, 97, 45]], minForce: 0, maxForce: 3000}
  - {name: west, type: cable, pullPoint: [-10, 0, 30], points: [[-97, 0, 45]], minForce: 0, maxForce: 3000}
  - {name: south, type: cable, pullPoint: [0, -10, 30], points: [[0, -97, 45]], minForce: 0, maxForce: 3000}
  - {name: east, type: cable, pullPoint: [10, 0, 30], points: [[97, 0, 45]], minForce: 0, maxForce: 3000}
sensors:
  # string potentiometers beside the cables: from the base, 40 mm below each pull point (the pull
  # points themselves are in the open cut-out), to the cable's attachment on the arm
  - {name: north_route, points: [[0, 10, -10], [0, 97, 45]]}
  - {name: west_route, points: [[-10, 0, -10], [-97, 0, 45]]}
  - {name: south_route, points: [[0, -10, -10], [0, -97, 45]]}
  - {name: east_route, points: [[10, 0, -10], [97, 0, 45]]}
effectors:
  - {name: tip, point: [0, 0, 125]}
task: inverse
goalTolerance: 0.2             # mm: with four cables for three directions the energy term (epsilon) biases the inverse
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}
control:
  period: 0.1
  kp: 0.14
  ki: 0.0003
  input: force
  targets: [[-1.879, -4.541, 102.872], [2.192, -0.361, 103.163], [-1.889, 3.692, 103.010], [-5.980, -0.445, 102.652], [-1.879, -4.541, 102.872]]
  periodsPerTarget: 15
  plant:
    youngModulusScale: 0.8
    payload:
      - {box: [-20, -20, 115, 20, 20, 130], force: [0, 0, -294.3]}   # 30 g
    sensorResolution: 0.01
  disturbance:
    atPeriod: 45
    loads:
      - {box: [-20, -20, 115, 20, 20, 130], force: [100, 0, 0]}
