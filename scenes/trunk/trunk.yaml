# SoftRobots Trunk (examples/tutorials/Trunk/trunk.py, SoftRobots 69d2b7bb), inverse mode: 8 cables
# (4 long, 4 short) drive the tip centre. Values from ../shared SCENE.md. Units mm, kg, s (mN, kPa).
units: mm-kg-s
mesh: trunk.vtk               # legacy VTK, binary; only the tetrahedra are read
material: {youngModulus: 450, poissonRatio: 0.45, totalMass: 0.042}
gravity: [0, -9810, 0]        # perpendicular to the trunk axis (+z)
fixed:
  - box: [-20, -20, 0, 20, 20, 20]   # 86 nodes
formulation: corotational
method: large                 # SOFA's TetrahedronFEMForceField default
# No fixed pull point (hasPullPoint false in trunk.py): point 0 is the mesh point at the base (z = 0)
# and the length runs along all mapped points. Cable i is the template of SCENE.md rotated about +z by
# 1.57 i rad (1.57, not pi/2, as in trunk.py); base points written exactly. Most routing points lie in
# the cable channels, slightly outside the tets (barycentric down to about -0.2).
# CableActuator limits: minForce 0, maxPositiveDisp 70 (long) / 40 (short), maxDispVariation 1 per step.
actuators:
  - name: L0
    type: cable
    hasPullPoint: false
    minForce: 0
    maxPositiveDisp: 70
    maxDispVariation: 1
    points: [[0, 10, 0], [0, 10, 21], [0, 10, 27], [0, 9.2827, 38.4853],
             [0, 9.2827, 44.4853], [0, 8.5653, 55.9706], [0, 8.5653, 61.9706], [0, 7.848, 73.4559],
             [0, 7.848, 79.4559], [0, 7.1306, 90.9412], [0, 7.1306, 96.9412], [0, 6.4133, 108.4265],
             [0, 6.4133, 114.4265], [0, 5.6959, 125.9117], [0, 5.6959, 131.9117], [0, 4.9786, 143.397],
             [0, 4.9786, 149.397], [0, 4.2612, 160.8823], [0, 4.2612, 166.8823], [0, 3.5439, 178.3676],
             [0, 3.5439, 184.3676]]
  - name: L1
    type: cable
    hasPullPoint: false
    minForce: 0
    maxPositiveDisp: 70
    maxDispVariation: 1
    points: [[-10, 0, 0], [-10, 0.008, 21], [-10, 0.008, 27], [-9.2827, 0.0074, 38.4853],
             [-9.2827, 0.0074, 44.4853], [-8.5653, 0.0068, 55.9706], [-8.5653, 0.0068, 61.9706], [-7.848, 0.0062, 73.4559],
             [-7.848, 0.0062, 79.4559], [-7.1306, 0.0057, 90.9412], [-7.1306, 0.0057, 96.9412], [-6.4133, 0.0051, 108.4265],
             [-6.4133, 0.0051, 114.4265], [-5.6959, 0.0045, 125.9117], [-5.6959, 0.0045, 131.9117], [-4.9786, 0.004, 143.397],
             [-4.9786, 0.004, 149.397], [-4.2612, 0.0034, 160.8823], [-4.2612, 0.0034, 166.8823], [-3.5439, 0.0028, 178.3676],
             [-3.5439, 0.0028, 184.3676]]
  - name: L2
    type: cable
    hasPullPoint: false
    minForce: 0
    maxPositiveDisp: 70
    maxDispVariation: 1
    points: [[0, -10, 0], [-0.0159, -10, 21], [-0.0159, -10, 27], [-0.0148, -9.2826, 38.4853],
             [-0.0148, -9.2826, 44.4853], [-0.0136, -8.5653, 55.9706], [-0.0136, -8.5653, 61.9706], [-0.0125, -7.848, 73.4559],
             [-0.0125, -7.848, 79.4559], [-0.0114, -7.1306, 90.9412], [-0.0114, -7.1306, 96.9412], [-0.0102, -6.4133, 108.4265],
             [-0.0102, -6.4133, 114.4265], [-0.0091, -5.6959, 125.9117], [-0.0091, -5.6959, 131.9117], [-0.0079, -4.9786, 143.397],
             [-0.0079, -4.9786, 149.397], [-0.0068, -4.2612, 160.8823], [-0.0068, -4.2612, 166.8823], [-0.0056, -3.5439, 178.3676],
             [-0.0056, -3.5439, 184.3676]]
  - name: L3
    type: cable
    hasPullPoint: false
    minForce: 0
    maxPositiveDisp: 70
    maxDispVariation: 1
    points: [[10, 0, 0], [10, -0.0239, 21], [10, -0.0239, 27], [9.2826, -0.0222, 38.4853],
             [9.2826, -0.0222, 44.4853], [8.5653, -0.0205, 55.9706], [8.5653, -0.0205, 61.9706], [7.8479, -0.0187, 73.4559],
             [7.8479, -0.0187, 79.4559], [7.1306, -0.017, 90.9412], [7.1306, -0.017, 96.9412], [6.4133, -0.0153, 108.4265],
             [6.4133, -0.0153, 114.4265], [5.6959, -0.0136, 125.9117], [5.6959, -0.0136, 131.9117], [4.9786, -0.0119, 143.397],
             [4.9786, -0.0119, 149.397], [4.2612, -0.0102, 160.8823], [4.2612, -0.0102, 166.8823], [3.5439, -0.0085, 178.3676],
             [3.5439, -0.0085, 184.3676]]
  - name: S0
    type: cable
    hasPullPoint: false
    minForce: 0
    maxPositiveDisp: 40
    maxDispVariation: 1
    points: [[0, 10, 0], [0, 10, 21], [0, 10, 27], [0, 9.2827, 38.4853],
             [0, 9.2827, 44.4853], [0, 8.5653, 55.9706], [0, 8.5653, 61.9706], [0, 7.848, 73.4559],
             [0, 7.848, 79.4559], [0, 7.1306, 90.9412], [0, 7.1306, 96.9412]]
  - name: S1
    type: cable
    hasPullPoint: false
    minForce: 0
    maxPositiveDisp: 40
    maxDispVariation: 1
    points: [[-10, 0, 0], [-10, 0.008, 21], [-10, 0.008, 27], [-9.2827, 0.0074, 38.4853],
             [-9.2827, 0.0074, 44.4853], [-8.5653, 0.0068, 55.9706], [-8.5653, 0.0068, 61.9706], [-7.848, 0.0062, 73.4559],
             [-7.848, 0.0062, 79.4559], [-7.1306, 0.0057, 90.9412], [-7.1306, 0.0057, 96.9412]]
  - name: S2
    type: cable
    hasPullPoint: false
    minForce: 0
    maxPositiveDisp: 40
    maxDispVariation: 1
    points: [[0, -10, 0], [-0.0159, -10, 21], [-0.0159, -10, 27], [-0.0148, -9.2826, 38.4853],
             [-0.0148, -9.2826, 44.4853], [-0.0136, -8.5653, 55.9706], [-0.0136, -8.5653, 61.9706], [-0.0125, -7.848, 73.4559],
             [-0.0125, -7.848, 79.4559], [-0.0114, -7.1306, 90.9412], [-0.0114, -7.1306, 96.9412]]
  - name: S3
    type: cable
    hasPullPoint: false
    minForce: 0
    maxPositiveDisp: 40
    maxDispVariation: 1
    points: [[10, 0, 0], [10, -0.0239, 21], [10, -0.0239, 27], [9.2826, -0.0222, 38.4853],
             [9.2826, -0.0222, 44.4853], [8.5653, -0.0205, 55.9706], [8.5653, -0.0205, 61.9706], [7.8479, -0.0187, 73.4559],
             [7.8479, -0.0187, 79.4559], [7.1306, -0.017, 90.9412], [7.1306, -0.017, 96.9412]]
effectors:
  - name: tip
    point: [0, 0, 195]          # tip centre, inside the mesh (SOFA target starts at (0, 0, 200))
    # Goals chosen here: the slack trunk droops under its weight to a tip near (-0.3, -154, 79) (a
    # static run); first lift it a few mm (top cables L0/S0), then move it 5 mm towards -x (L1/S1).
    trajectory: [[0, -150, 83], [-5, -150, 83]]
# trunk.py sets epsilon 0.1; with it Tendril's converged mode stops ~3 mm short of the goal and its
# Newton/QP loop does not settle (relative residual ~1e-2 after 500 iterations), so the default is used.
# (epsilon 0 reaches the goal exactly but with antagonistic tensions of up to 320 mN.)
epsilon: 1.0e-3
task: inverse
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 200}
