#!/usr/bin/env python3
"""Export each chamber's closed inner surface from cbha.msh as an ASCII STL.

The triangles are the gmsh surface elements of the chamber's Physical Surface (101-103: section 1,
201-203: section 2), so every STL vertex is a mesh node. Each triangle is checked to be a face of
exactly one tetrahedron and is oriented with its normal pointing out of the material (into the
void); the surface is checked to be closed (every edge shared by exactly two triangles).
Usage: python3 make_chambers.py [cbha.msh]
"""
import sys, collections

msh = sys.argv[1] if len(sys.argv) > 1 else "cbha.msh"
lines = open(msh).read().split("\n")
i = lines.index("$Nodes"); n = int(lines[i + 1])
X = {}
for l in lines[i + 2:i + 2 + n]:
    t = l.split(); X[int(t[0])] = tuple(map(float, t[1:4]))
i = lines.index("$Elements"); n = int(lines[i + 1])
tets, tris = [], collections.defaultdict(list)
for l in lines[i + 2:i + 2 + n]:
    t = list(map(int, l.split())); typ, ntag = t[1], t[2]; phys = t[3]; nodes = t[3 + ntag:]
    if typ == 4: tets.append(nodes)
    elif typ == 2: tris[phys].append(nodes)
face_tets = collections.defaultdict(list)
for tet in tets:
    for k in range(4):
        f = tet[:k] + tet[k + 1:]
        face_tets[frozenset(f)].append(tet[k])   # the opposite node

def sub(a, b): return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
def dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

names = {101: "chamber_1a", 102: "chamber_1b", 103: "chamber_1c",
         201: "chamber_2a", 202: "chamber_2b", 203: "chamber_2c"}
for phys, name in names.items():
    out, vol = [], 0.0
    for tri in tris[phys]:
        opp = face_tets.get(frozenset(tri), [])
        assert len(opp) == 1, f"{name}: triangle {tri} is a face of {len(opp)} tets"
        a, b, c = (X[v] for v in tri)
        nrm = cross(sub(b, a), sub(c, a))
        if dot(nrm, sub(X[opp[0]], a)) > 0:   # normal points into the tet: flip
            tri = [tri[0], tri[2], tri[1]]; b, c = c, b; nrm = cross(sub(b, a), sub(c, a))
        out.append((tri, nrm))
        vol += dot(a, cross(b, c)) / 6.0
    edges = collections.Counter()
    for tri, _ in out:
        for k in range(3):
            edges[frozenset((tri[k], tri[(k + 1) % 3]))] += 1
    bad = [e for e, m in edges.items() if m != 2]
    assert not bad, f"{name}: {len(bad)} edges not shared by exactly two triangles"
    with open(name + ".stl", "w") as f:
        f.write(f"solid {name}\n")
        for tri, nrm in out:
            s = dot(nrm, nrm) ** 0.5
            f.write("  facet normal %.6e %.6e %.6e\n    outer loop\n" % tuple(x / s for x in nrm))
            for v in tri: f.write("      vertex %.17g %.17g %.17g\n" % X[v])
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")
    # normals point into the void, so the signed volume is minus the chamber volume
    print(f"{name}.stl: {len(out)} triangles, {len({v for t, _ in out for v in t})} vertices, "
          f"closed, volume {-vol:.0f} mm^3")
print(f"{msh}: {len(X)} nodes, {len(tets)} tets")
