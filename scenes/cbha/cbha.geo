// Tendril CBHA-like trunk: 2 serial sections, each of 3 ribbed pneumatic tubes at 120 degrees.
// Units mm. Axis +z, base at z = 0 (clamped), tip at z = 206.
// Each section is 3 separate thick-walled tubes (the CBHA's bellows) joined only by plates: the base
// plate (z 0..8), the joint plate (z 95..111, both sections' end walls) and the tip plate (z 198..206).
// The plates are truncated cones, 100 mm wide at the base, 90 mm at the joint and 80 mm at the tip.
// Each tube's wall alternates soft bays and stiff rings (the folds of a bellows: axially soft,
// radially stiff); the tube's bore, closed by the plates, is the chamber.
// Mesh: gmsh -3 cbha.geo -format msh22 -o cbha.msh
SetFactory("OpenCASCADE");

L  = 103;                    // section length
R0 = 50; R1 = 45; R2 = 40;   // outer radius of the plates at z = 0, 103, 206
cap = 8;                     // plate thickness at the base, the tip and each side of the joint
// tubes: chamber (bore) radius, wall thickness, offset of the tube axis from the trunk axis
DefineConstant[ rc1 = 15, t1 = 4, d1 = 25 ];     // section 1: outer reach 44 (plate radius 45.4 at z 95)
DefineConstant[ rc2 = 13, t2 = 3.5, d2 = 22 ];   // section 2: outer reach 38.5 (plate radius 40.4 at z 198)
DefineConstant[ nr = 5, hr = 8 ];                // stiff rings per tube and their height
DefineConstant[ lc = 24, lcmin = 12 ];        // mesh size (max, min)

// plates
Cone(1) = {0, 0, 0, 0, 0, cap, R0, R0 - (R0 - R1) * cap / L};
Cone(2) = {0, 0, L - cap, 0, 0, 2 * cap, R0 - (R0 - R1) * (L - cap) / L, R1 - (R1 - R2) * cap / L};
Cone(3) = {0, 0, 2 * L - cap, 0, 0, cap, R2 + (R1 - R2) * cap / L, R2};
plates() = {1, 2, 3};

// tube wall segments: bays and rings alternating, rings evenly spaced, bays at both ends
lt = L - 2 * cap;                 // tube length between the plates
hb = (lt - nr * hr) / (nr + 1);   // bay height
bays() = {}; rings() = {};
For s In {0:1}
  z0 = s * L + cap;
  If (s == 0)
    rc = rc1; t = t1; d = d1;
  Else
    rc = rc2; t = t2; d = d2;
  EndIf
  For k In {0:2}
    a = k * 2 * Pi / 3;
    x = d * Cos(a); y = d * Sin(a);
    z = z0;
    For j In {0:2 * nr}
      h = hb;
      If (j % 2 == 1)
        h = hr;
      EndIf
      o = newv; Cylinder(o) = {x, y, z, 0, 0, h, rc + t};
      i = newv; Cylinder(i) = {x, y, z, 0, 0, h, rc};
      w() = BooleanDifference{ Volume{o}; Delete; }{ Volume{i}; Delete; };
      If (j % 2 == 1)
        rings() += w();
      Else
        bays() += w();
      EndIf
      z += h;
    EndFor
  EndFor
EndFor
f() = BooleanFragments{ Volume{plates()}; Delete; }{ Volume{bays(), rings()}; Delete; };

// classify the fragments by their centre (all are kept by BooleanFragments with the same tags
// for these simple, touching-only pieces, but select again to be safe)
pl() = {}; b1() = {}; b2() = {}; rg() = {};
all() = Volume{:};
For q In {0:#all() - 1}
  bb() = BoundingBox Volume{all(q)};
  zc = 0.5 * (bb(2) + bb(5)); dz = bb(5) - bb(2);
  If (bb(3) - bb(0) > 60)
    pl() += all(q);
  ElseIf (Fabs(dz - hr) < 1e-3)
    rg() += all(q);
  ElseIf (zc < L)
    b1() += all(q);
  Else
    b2() += all(q);
  EndIf
EndFor

// a mesh node at the tip centre (the effector point)
top() = Surface In BoundingBox{-R2 - 1, -R2 - 1, 2 * L - 0.1, R2 + 1, R2 + 1, 2 * L + 0.1};
Point(100000) = {0, 0, 2 * L};
Point{100000} In Surface{top(0)};

Physical Volume("bays1", 1) = {b1()};
Physical Volume("bays2", 2) = {b2()};
Physical Volume("rings", 3) = {rg()};
Physical Volume("plates", 4) = {pl()};

// chamber walls (bore and the two plate faces that close it), found by bounding boxes
e = 0.5;
nm[] = Str("a", "b", "c");
For k In {0:2}
  a = k * 2 * Pi / 3;
  x = d1 * Cos(a); y = d1 * Sin(a);
  s1() = Surface In BoundingBox{x - rc1 - e, y - rc1 - e, cap - e, x + rc1 + e, y + rc1 + e, L - cap + e};
  Physical Surface(StrCat("chamber_1", nm[k]), 101 + k) = {s1()};
  x = d2 * Cos(a); y = d2 * Sin(a);
  s2() = Surface In BoundingBox{x - rc2 - e, y - rc2 - e, L + cap - e, x + rc2 + e, y + rc2 + e, 2 * L - cap + e};
  Physical Surface(StrCat("chamber_2", nm[k]), 201 + k) = {s2()};
EndFor

Mesh.CharacteristicLengthMax = lc;
Mesh.CharacteristicLengthMin = lcmin;
Mesh.Algorithm3D = 1;     // Delaunay
Mesh.Optimize = 1;
Mesh.SaveAll = 0;         // only physical groups
