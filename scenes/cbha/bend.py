#!/usr/bin/env python3
"""Bend angle of each CBHA section from a Tendril run.

Usage: python3 bend.py OUTDIR [cbha.msh]
The joint plate (z 95..111) and the tip plate (z 198..206) are stiff, so each moves nearly rigidly.
Fits the best rotation to each plate's displaced nodes (Horn's quaternion method, least squares).
Section 1's bend is the joint plate's rotation angle; section 2's is the tip plate's rotation
relative to the joint plate. Also prints the bending direction (azimuth of the plate's tilted
normal, degrees from +x), the fit residual and the tip-centre position.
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
    m = len(A); A = [r[:] for r in A]; V = [[float(i == j) for j in range(m)] for i in range(m)]
    pairs = [(p, q) for p in range(m) for q in range(p + 1, m)]
    for _ in range(100):
        p, q = max(pairs, key=lambda t: abs(A[t[0]][t[1]]))
        if abs(A[p][q]) < 1e-12 * max(1.0, max(abs(A[k][k]) for k in range(m))): break
        th = 0.5 * math.atan2(2 * A[p][q], A[q][q] - A[p][p]); c, s = math.cos(th), math.sin(th)
        for k in range(m):
            akp, akq = A[k][p], A[k][q]; A[k][p] = c * akp - s * akq; A[k][q] = s * akp + c * akq
        for k in range(m):
            apk, aqk = A[p][k], A[q][k]; A[p][k] = c * apk - s * aqk; A[q][k] = s * apk + c * aqk
        for k in range(m):
            vkp, vkq = V[k][p], V[k][q]; V[k][p] = c * vkp - s * vkq; V[k][q] = s * vkp + c * vkq
    return [A[i][i] for i in range(m)], V


def rigid_fit(z0, z1):
    """Best rotation (3x3) and centroids of the nodes with z0 <= z <= z1 (rest), with rms residual."""
    idx = [k for k in range(n) if z0 - 1e-6 <= X[k][2] <= z1 + 1e-6]
    P = [X[k] for k in idx]; Q = [tuple(X[k][j] + U[k][j] for j in range(3)) for k in idx]
    cp = [sum(p[j] for p in P) / len(P) for j in range(3)]
    cq = [sum(q[j] for q in Q) / len(Q) for j in range(3)]
    S = [[sum((p[a] - cp[a]) * (q[b] - cq[b]) for p, q in zip(P, Q)) for b in range(3)] for a in range(3)]
    (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = S
    N = [[xx + yy + zz, yz - zy, zx - xz, xy - yx],
         [yz - zy, xx - yy - zz, xy + yx, zx + xz],
         [zx - xz, xy + yx, -xx + yy - zz, yz + zy],
         [xy - yx, zx + xz, yz + zy, -xx - yy + zz]]
    w, V = jacobi_eig(N); k = max(range(4), key=lambda i: w[i])
    q0, q1, q2, q3 = (V[j][k] for j in range(4))
    R = [[q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
         [2 * (q1 * q2 + q0 * q3), q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3, 2 * (q2 * q3 - q0 * q1)],
         [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3]]
    res = 0.0
    for p, q in zip(P, Q):
        r = [sum(R[a][b] * (p[b] - cp[b]) for b in range(3)) + cq[a] - q[a] for a in range(3)]
        res += sum(x * x for x in r)
    return R, cq, math.sqrt(res / len(P)), len(P)


def angle(R):
    return math.degrees(math.acos(max(-1.0, min(1.0, (R[0][0] + R[1][1] + R[2][2] - 1) / 2))))


def matmul_t(A, B):  # A^T B
    return [[sum(A[k][i] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


R1, c1, r1, k1 = rigid_fit(95.0, 111.0)
R2, c2, r2, k2 = rigid_fit(198.0, 206.0)
az = lambda R: math.degrees(math.atan2(R[1][2], R[0][2]))   # azimuth of R e_z
tip = min(range(n), key=lambda k: (X[k][0]) ** 2 + X[k][1] ** 2 + (X[k][2] - 206) ** 2)
t = [X[tip][j] + U[tip][j] for j in range(3)]
print(f"section 1: bend {angle(R1):6.2f} deg towards azimuth {az(R1):7.1f} deg "
      f"(joint plate, {k1} nodes, fit rms {r1:.2f} mm)")
print(f"section 2: bend {angle(matmul_t(R1, R2)):6.2f} deg relative to section 1 (tip tilt {angle(R2):.2f} deg "
      f"towards azimuth {az(R2):.1f}; tip plate {k2} nodes, fit rms {r2:.2f} mm)")
print(f"tip centre (node {tip}): ({t[0]:.1f}, {t[1]:.1f}, {t[2]:.1f}) mm")
