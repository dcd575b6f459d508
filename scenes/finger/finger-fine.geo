// Remesh the SoftRobots Finger from its surface (finger.stl) into about 2,000 tetrahedra:
//   gmsh -3 finger-fine.geo -o finger-fine.msh   (Debian gmsh 4.8.4: 2,096 tetrahedra)
Merge "finger.stl";
angle = 40;
ClassifySurfaces{angle * Pi / 180, 1, 1, Pi};
CreateGeometry;
Surface Loop(1) = Surface{:};
Volume(1) = {1};
Physical Volume(1) = {1};
Mesh.CharacteristicLengthMax = 4.0;
Mesh.CharacteristicLengthMin = 4.0;
Mesh.MshFileVersion = 2.2;
