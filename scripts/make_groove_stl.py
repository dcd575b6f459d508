#!/usr/bin/env python3
"""Writes scenes/finger-obstacle/groove.stl: a block with a V-groove along x cut into its underside,
the closed surface that scenes/finger-obstacle/finger-groove.yaml uses as a mesh obstacle.

The profile in the (z, y) plane is extruded from x = -118 to x = -78 (mm). The groove's mouth is
16 mm wide at y = 18 (z from -0.5 to 15.5, centred over the Finger's width 0..15) and its apex is
8 mm up, at (z, y) = (7.5, 26): walls at 45 degrees. The block spans z -15..30 and y 18..35.
Usage: python3 scripts/make_groove_stl.py [OUT.stl]
"""
import sys

# the profile, counter-clockwise in the (z, y) plane (so clockwise seen from +x, where z points left)
PROFILE = [(-15.0, 18.0), (-0.5, 18.0), (7.5, 26.0), (15.5, 18.0), (30.0, 18.0), (30.0, 35.0), (-15.0, 35.0)]
# the profile cut into triangles (indices into PROFILE, counter-clockwise)
CAP = [(0, 1, 6), (1, 2, 6), (2, 5, 6), (2, 3, 5), (3, 4, 5)]
X0, X1 = -118.0, -78.0


def point(x, zy):
    return (x, zy[1], zy[0])


def triangles():
    n = len(PROFILE)
    out = []
    # the cap at x0 faces -x and the cap at x1 faces +x: the profile's order faces -x
    for a, b, c in CAP:
        out.append((point(X1, PROFILE[a]), point(X1, PROFILE[c]), point(X1, PROFILE[b])))
        out.append((point(X0, PROFILE[a]), point(X0, PROFILE[b]), point(X0, PROFILE[c])))
    for i in range(n):
        j = (i + 1) % n
        p0, p1 = point(X0, PROFILE[i]), point(X0, PROFILE[j])
        q0, q1 = point(X1, PROFILE[i]), point(X1, PROFILE[j])
        out.append((p0, q1, p1))
        out.append((p0, q0, q1))
    return out


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "scenes/finger-obstacle/groove.stl"
    with open(path, "w") as f:
        f.write("solid groove\n")
        for t in triangles():
            f.write(" facet normal 0 0 0\n  outer loop\n")
            for v in t:
                f.write("   vertex %.17g %.17g %.17g\n" % v)
            f.write("  endloop\n endfacet\n")
        f.write("endsolid groove\n")


if __name__ == "__main__":
    main()
