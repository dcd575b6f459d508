# CBHA-like trunk, forward task: chamber 1a (section 1, at +x) and chamber 2a (section 2, at +x) at
# 50 kPa (0.5 bar), ramped 10 kPa a goal; both sections bend away from the chambers, towards -x.
units: mm-kg-s
mesh: cbha.msh                # gmsh 2.2 from cbha.geo: 1177 nodes, 4588 tets
# Effective material of the printed bellows (see README): soft bays E 200 kPa, nu 0.3; the stiff rings
# (region 3, the ribs of the bellows) E 5 MPa. Density of polyamide, 1.1 g/cm^3.
material: {youngModulus: 200, poissonRatio: 0.3, massDensity: 1.1e-6}
materials:
  - {region: 3, youngModulus: 5000}
gravity: [0, 0, -9810]        # along -z: the trunk stands upright on its clamped base
fixed:
  - box: [-51, -51, -0.01, 51, 51, 0.01]   # the base face z = 0
formulation: corotational
method: polar
actuators:
  - {name: chamber_1a, type: cavity, surface: chamber_1a.stl, valueType: pressure, trajectory: [10, 20, 30, 40, 50]}
  - {name: chamber_1b, type: cavity, surface: chamber_1b.stl, valueType: pressure, value: 0}
  - {name: chamber_1c, type: cavity, surface: chamber_1c.stl, valueType: pressure, value: 0}
  - {name: chamber_2a, type: cavity, surface: chamber_2a.stl, valueType: pressure, trajectory: [10, 20, 30, 40, 50]}
  - {name: chamber_2b, type: cavity, surface: chamber_2b.stl, valueType: pressure, value: 0}
  - {name: chamber_2c, type: cavity, surface: chamber_2c.stl, valueType: pressure, value: 0}
sensors:
  - name: length_1a
    type: length
    points: [[47, 0, 0], [46.5, 0, 10.3], [46, 0, 20.6], [45.5, 0, 30.9], [45, 0, 41.2], [44.5, 0, 51.5], [44, 0, 61.8], [43.5, 0, 72.1], [43, 0, 82.4], [42.5, 0, 92.7], [42, 0, 103]]
  - name: length_1b
    type: length
    points: [[-23.5, 40.7, 0], [-23.25, 40.27, 10.3], [-23, 39.84, 20.6], [-22.75, 39.4, 30.9], [-22.5, 38.97, 41.2], [-22.25, 38.54, 51.5], [-22, 38.11, 61.8], [-21.75, 37.67, 72.1], [-21.5, 37.24, 82.4], [-21.25, 36.81, 92.7], [-21, 36.37, 103]]
  - name: length_1c
    type: length
    points: [[-23.5, -40.7, 0], [-23.25, -40.27, 10.3], [-23, -39.84, 20.6], [-22.75, -39.4, 30.9], [-22.5, -38.97, 41.2], [-22.25, -38.54, 51.5], [-22, -38.11, 61.8], [-21.75, -37.67, 72.1], [-21.5, -37.24, 82.4], [-21.25, -36.81, 92.7], [-21, -36.37, 103]]
  - name: length_2a
    type: length
    points: [[42, 0, 103], [41.5, 0, 113.3], [41, 0, 123.6], [40.5, 0, 133.9], [40, 0, 144.2], [39.5, 0, 154.5], [39, 0, 164.8], [38.5, 0, 175.1], [38, 0, 185.4], [37.5, 0, 195.7], [37, 0, 206]]
  - name: length_2b
    type: length
    points: [[-21, 36.37, 103], [-20.75, 35.94, 113.3], [-20.5, 35.51, 123.6], [-20.25, 35.07, 133.9], [-20, 34.64, 144.2], [-19.75, 34.21, 154.5], [-19.5, 33.77, 164.8], [-19.25, 33.34, 175.1], [-19, 32.91, 185.4], [-18.75, 32.48, 195.7], [-18.5, 32.04, 206]]
  - name: length_2c
    type: length
    points: [[-21, -36.37, 103], [-20.75, -35.94, 113.3], [-20.5, -35.51, 123.6], [-20.25, -35.07, 133.9], [-20, -34.64, 144.2], [-19.75, -34.21, 154.5], [-19.5, -33.77, 164.8], [-19.25, -33.34, 175.1], [-19, -32.91, 185.4], [-18.75, -32.48, 195.7], [-18.5, -32.04, 206]]
effectors:
  - {name: tip, point: [0, 0, 206]}   # a mesh node (node 63) at the centre of the tip face
task: forward
mode: converged
# pressure is a follower load without its curvature term in the tangent: linear convergence
solver: {linear: cholmod, tolerance: 1.0e-8, incrementTolerance: 1.0e-8, maxIterations: 500}
