# SoftRobots.Inverse Diamond (examples/sofapython3/robots/Diamond.py, 3e93003f; mesh and cables as in
# SoftRobots DiamondRobot.py, 69d2b7bb): 4 cables drive the top point. Values from ../shared SCENE.md.
# Units mm, kg, s (forces mN, moduli kPa).
units: mm-kg-s
mesh: diamond.vtk             # VTK XML despite the extension
transform: {rotation: [90, 0, 0], translation: [0, 0, 35]}   # (x,y,z) -> (x, -z, y+35); base z ~ -37, tip z ~ 125.7
material: {youngModulus: 180, poissonRatio: 0.45, totalMass: 0.5}
gravity: [0, 0, -9810]
fixed:
  - box: [-15, -15, -40, 15, 15, 10]   # 58 nodes
formulation: corotational
method: large                 # SOFA's TetrahedronFEMForceField default
# One routing point per cable (its attachment, slightly outside the mesh: barycentric >= -0.046);
# the pull point is fixed in space. CableActuator: maxPositiveDisp 20, minForce 0.
actuators:
  - {name: north, type: cable, pullPoint: [0, 10, 30], points: [[0, 97, 45]], minForce: 0, maxPositiveDisp: 20}
  - {name: west, type: cable, pullPoint: [-10, 0, 30], points: [[-97, 0, 45]], minForce: 0, maxPositiveDisp: 20}
  - {name: south, type: cable, pullPoint: [0, -10, 30], points: [[0, -97, 45]], minForce: 0, maxPositiveDisp: 20}
  - {name: east, type: cable, pullPoint: [10, 0, 30], points: [[97, 0, 45]], minForce: 0, maxPositiveDisp: 20}
# PositionEffector on (0, 0, 125), all 3 directions. Under this weight (4905 mN) the slack robot sags:
# the tip rests at about (-2.5, -0.5, 93.8). Goals chosen here a few mm from that rest tip: up (pulling
# all four cables squeezes the waist and raises the top), then up and 3 mm towards +x (more west
# tension, east slack; (5, 0, 97) is out of reach of tension-only cables).
# The SOFA goal starts at the point itself and is moved interactively.
effectors:
  - name: tip
    point: [0, 0, 125]
    trajectory: [[0, 0, 98], [3, 0, 99]]
task: inverse
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}
