// Tendril CBHA-like trunk: 2 serial sections, 3 pneumatic chambers each at 120 degrees.
// Units mm. Axis +z, base at z = 0 (clamped), tip at z = 206.
// Outer shape: truncated cones, 100 mm wide at the base, 90 mm at the joint, 80 mm at the tip.
// Chambers: closed cylindrical voids (walls of material at both ends of each section).
// Rings: 3 thin slabs per section (region 3), made stiff in the scene to act as bellows ribs.
// Mesh: gmsh -3 cbha.geo -format msh22 -o cbha.msh
SetFactory("OpenCASCADE");

L  = 103;          // section length
R0 = 50; R1 = 45; R2 = 40;   // outer radius at z = 0, 103, 206
cap = 8;           // end-wall thickness at the base, the joint (2 x 8) and the tip
// section 1 chambers
rc1 = 14; d1 = 25;
// section 2 chambers
rc2 = 12.5; d2 = 22;

Cone(1) = {0, 0, 0, 0, 0, L, R0, R1};
Cone(2) = {0, 0, L, 0, 0, L, R1, R2};

For k In {0:2}
  a = k * 2 * Pi / 3;
  Cylinder(11 + k) = {d1 * Cos(a), d1 * Sin(a), cap, 0, 0, L - 2 * cap, rc1};
  Cylinder(21 + k) = {d2 * Cos(a), d2 * Sin(a), L + cap, 0, 0, L - 2 * cap, rc2};
EndFor

v1() = BooleanDifference{ Volume{1}; Delete; }{ Volume{11, 12, 13}; Delete; };
v2() = BooleanDifference{ Volume{2}; Delete; }{ Volume{21, 22, 23}; Delete; };
// Stiff rings, the ribs of the bellows: nr thin horizontal slabs per section across the chamber
// region, conforming to the mesh (region "rings", made stiff in the scene). They keep the chamber
// walls from ballooning out and leave the soft bays between them free to extend axially.
nr = 3; h = 6;     // rings per section, ring thickness
rings() = {};
For s In {0:1}
  For k In {1:nr}
    zc = s * L + cap + k * (L - 2 * cap) / (nr + 1);
    t = newv; Cylinder(t) = {0, 0, zc - h / 2, 0, 0, h, R0 + 10};
    If (s == 0)
      rings() += BooleanIntersection{ Volume{v1()}; }{ Volume{t}; Delete; };
    Else
      rings() += BooleanIntersection{ Volume{v2()}; }{ Volume{t}; Delete; };
    EndIf
  EndFor
EndFor
f() = BooleanFragments{ Volume{v1(), v2()}; Delete; }{ Volume{rings()}; Delete; };

ringv() = {};
For s In {0:1}
  For k In {1:nr}
    zc = s * L + cap + k * (L - 2 * cap) / (nr + 1);
    ringv() += Volume In BoundingBox{-R0 - 1, -R0 - 1, zc - h / 2 - 0.01, R0 + 1, R0 + 1, zc + h / 2 + 0.01};
  EndFor
EndFor
sec1() = Volume In BoundingBox{-R0 - 1, -R0 - 1, -0.01, R0 + 1, R0 + 1, L + 0.01};
sec2() = Volume In BoundingBox{-R0 - 1, -R0 - 1, L - 0.01, R0 + 1, R0 + 1, 2 * L + 0.01};
sec1() -= ringv(); sec2() -= ringv();

// a mesh node at the tip centre (the effector point)
top() = Surface In BoundingBox{-R2 - 1, -R2 - 1, 2 * L - 0.1, R2 + 1, R2 + 1, 2 * L + 0.1};
Point(1000) = {0, 0, 2 * L};
Point{1000} In Surface{top(0)};

Physical Volume("section1", 1) = {sec1()};
Physical Volume("section2", 2) = {sec2()};
Physical Volume("rings", 3) = {ringv()};

// chamber inner surfaces, found by bounding boxes around each void
e = 0.5;
For k In {0:2}
  a = k * 2 * Pi / 3;
  x = d1 * Cos(a); y = d1 * Sin(a);
  s1() = Surface In BoundingBox{x - rc1 - e, y - rc1 - e, cap - e, x + rc1 + e, y + rc1 + e, L - cap + e};
  Physical Surface(Sprintf("chamber_1%g", k + 1), 101 + k) = {s1()};
  x = d2 * Cos(a); y = d2 * Sin(a);
  s2() = Surface In BoundingBox{x - rc2 - e, y - rc2 - e, L + cap - e, x + rc2 + e, y + rc2 + e, 2 * L - cap + e};
  Physical Surface(Sprintf("chamber_2%g", k + 1), 201 + k) = {s2()};
EndFor

Mesh.CharacteristicLengthMax = 22;
Mesh.CharacteristicLengthMin = 8;
Mesh.Algorithm3D = 1;     // Delaunay
Mesh.Optimize = 1;
Mesh.SaveAll = 0;         // only physical groups: the two volumes and the six chamber surfaces
