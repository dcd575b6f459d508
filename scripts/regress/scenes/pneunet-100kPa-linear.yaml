# SoftRobots PneuNet finger (examples/tutorials/PneunetGripper/details/step6-..., SoftRobots 69d2b7bb):
# one pneumatic cavity bends the finger; here as an inverse task driving the tip. Values from
# ../shared SCENE.md (part A, tutorial). Units mm, kg, s (pressure kPa = mN/mm^2, forces mN).
units: mm-kg-s
mesh: ../../../scenes/pneunet/pneunetCutCoarse.vtk    # the mesh of the step scenes (376 nodes); the cavity maps into it
material: {youngModulus: 500, poissonRatio: 0.3, totalMass: 0.04}
# stiff (inextensible) layer: a second FEM, E 1500, nu 0.3, on tets whose centroid lies in the box,
# added on top of the body (E 500 + 1500 there); 100 tets of the coarse mesh
materials:
  - {box: [-100, 22.5, -8, -19, 28, 8], youngModulus: 1500, poissonRatio: 0.3, add: true}
gravity: [-9810, 0, 0]        # step 6
fixed:
  - box: [-10, 0, -20, 0, 30, 20]   # 25 nodes (SOFA: RestShapeSprings 1e12)
formulation: corotational
method: large                 # SOFA's TetrahedronFEMForceField default
# SurfacePressureConstraint in SOFA, pressure-controlled: value 1, stepped by 0.01 in [0, 1.5]. SOFA's
# pressure value is a multiplier over one step: physical = value / dt (dt 0.01), so 1 -> 100 kPa and
# the range is [0, 150] kPa. Here the inverse problem chooses the pressure within that range.
actuators:
  - name: cavity
    type: cavity
    valueType: pressure
    value: 100
    surface: ../../../scenes/pneunet/pneunetCavityCut.stl
    minPressure: 0
    maxPressure: 150
# one actuator, one controlled direction: nothing to regularize, so no energy term (the default
# 1e-3 leaves the tip 8 um short)
epsilon: 0
task: forward
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 200}
