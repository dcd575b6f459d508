#!/usr/bin/env python3
"""Bend angle of each CBHA section from a Tendril run.

Usage: python3 bend.py OUTDIR [cbha.msh]
Fits a plane to the displaced nodes of the joint face (z = 103) and of the tip face (z = 206).
Section 1's bend is the tilt of the joint face from +z; section 2's is the angle between the tip
face and the joint face (its bend relative to section 1). Also prints the bending direction
(azimuth of the tilt, degrees from +x) and the tip-centre displacement.
"""
import sys, math, csv

out = sys.argv[1]; msh = sys.argv[2] if len(sys.argv) > 2 else "cbha.msh"
lines = open(msh).read().split("\n")
i = lines.index("$Nodes"); n = int(lines[i + 1])
X = [tuple(map(float, l.split()[1:4])) for l in lines[i + 2:i + 2 + n]]
U = [None] * n
for row in csv.DictReader(open(out + "/displacements.csv")):
    U[int(row["node"])] = (float(row["ux"]), float(row["uy"]), float(row["uz"]))

def jacobi_eig(A):
    A = [r[:] for r in A]; V = [[float(i == j) for j in range(3)] for i in range(3)]
    for _ in range(50):
        p, q = max(((0, 1), (0, 2), (1, 2)), key=lambda t: abs(A[t[0]][t[1]]))
        if abs(A[p][q]) < 1e-14: break
        th = 0.5 * math.atan2(2 * A[p][q], A[q][q] - A[p][p]); c, s = math.cos(th), math.sin(th)
        for k in range(3):
            akp, akq = A[k][p], A[k][q]; A[k][p] = c * akp - s * akq; A[k][q] = s * akp + c * akq
        for k in range(3):
            apk, aqk = A[p][k], A[q][k]; A[p][k] = c * apk - s * aqk; A[q][k] = s * apk + c * aqk
        for k in range(3):
            vkp, vkq = V[k][p], V[k][q]; V[k][p] = c * vkp - s * vkq; V[k][q] = s * vkp + c * vkq
    return [A[i][i] for i in range(3)], V

def face(z0):
    P = [tuple(X[k][j] + U[k][j] for j in range(3)) for k in range(n) if abs(X[k][2] - z0) < 1e-6]
    c = [sum(p[j] for p in P) / len(P) for j in range(3)]
    C = [[sum((p[a] - c[a]) * (p[b] - c[b]) for p in P) for b in range(3)] for a in range(3)]
    w, V = jacobi_eig(C); k = min(range(3), key=lambda i: w[i])
    nrm = [V[j][k] for j in range(3)]
    if nrm[2] < 0: nrm = [-x for x in nrm]
    return c, nrm, len(P)

def ang(a, b):
    return math.degrees(math.acos(max(-1, min(1, sum(x * y for x, y in zip(a, b))))))

c1, n1, k1 = face(103.0); c2, n2, k2 = face(206.0)
az = lambda v: math.degrees(math.atan2(v[1], v[0]))
print(f"section 1: bend {ang(n1, (0, 0, 1)):6.2f} deg towards azimuth {az(n1):7.1f} deg "
      f"(joint face, {k1} nodes, centre moved {[round(c1[0], 2), round(c1[1], 2), round(c1[2] - 103, 2)]})")
rel = [a - b for a, b in zip(n2, n1)]
print(f"section 2: bend {ang(n2, n1):6.2f} deg relative to section 1 (tip tilt {ang(n2, (0, 0, 1)):.2f} deg "
      f"towards azimuth {az(n2):.1f}; tip face {k2} nodes, centre moved "
      f"{[round(c2[0], 2), round(c2[1], 2), round(c2[2] - 206, 2)]})")
