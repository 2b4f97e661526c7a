#!/usr/bin/env python3
"""The smallest correct external method for handeye (protocol version 1, docs/external.md),
standard library only: Park & Martin's closed form, as handeye's `park-martin` (and OpenCV's
CALIB_HAND_EYE_PARK) computes it, so a run with both shows the same errors.

handeye writes one request per line on stdin (a JSON object: the rig, the board, and per
station the robot's reported T_base_flange and the board pose T_cam_target, 4x4 row-major,
metres) and reads one response per line on stdout: {"base_from_cam": 4x4,
"flange_from_target": 4x4}, or eye-in-hand ("setup": "eye-in-hand" in the request)
{"flange_from_cam": 4x4, "base_from_target": 4x4}, or {"error": "text"}. Keys this client does
not use are ignored, as the protocol asks; with one camera (`[rig] cameras = 1`) each
T_cam_target is handeye's PnP pose of that view, so nothing changes here.

In a scenario file:

    methods = ["park-martin", "minimal"]

    [[external]]
    name = "minimal"
    command = ["python3", "../../examples/external/minimal.py"]
"""

import json
import math
import sys


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))]
            for i in range(len(a))]


def rigid_mul(a, b):
    """The product of two 4x4 rigid transforms (the last row taken as 0 0 0 1)."""
    b0, b1, b2 = b[0], b[1], b[2]
    rows = [[r[0] * b0[j] + r[1] * b1[j] + r[2] * b2[j] for j in range(4)] for r in a[:3]]
    for i in range(3):
        rows[i][3] += a[i][3]
    return rows + [[0.0, 0.0, 0.0, 1.0]]


def transpose(a):
    return [list(r) for r in zip(*a)]


def inverse(t):
    """Inverse of a 4x4 rigid transform."""
    r = [row[:3] for row in t[:3]]
    rt = transpose(r)
    p = [t[0][3], t[1][3], t[2][3]]
    q = [-sum(rt[i][k] * p[k] for k in range(3)) for i in range(3)]
    return [rt[0] + [q[0]], rt[1] + [q[1]], rt[2] + [q[2]], [0.0, 0.0, 0.0, 1.0]]


def rotation_vector(t):
    """log of the rotation part: axis times angle (radians)."""
    r = [row[:3] for row in t[:3]]
    c = max(-1.0, min(1.0, (r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0))
    angle = math.acos(c)
    v = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]]
    s = math.sqrt(sum(x * x for x in v))
    if angle < 1e-12:
        return [0.0, 0.0, 0.0]
    if s < 1e-9:  # a half turn: the axis from the symmetric part
        k = max(range(3), key=lambda i: r[i][i])
        axis = [(r[i][k] + (1.0 if i == k else 0.0)) / 2.0 for i in range(3)]
        n = math.sqrt(sum(x * x for x in axis))
        return [angle * x / n for x in axis]
    return [angle * x / s for x in v]


def jacobi_eigen(a):
    """Eigenvalues and eigenvectors (columns) of a symmetric 3x3 matrix."""
    a = [row[:] for row in a]
    v = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
    for _ in range(100):
        off = max((abs(a[i][j]), i, j) for i in range(3) for j in range(3) if i < j)
        if off[0] < 1e-15 * max(1.0, max(abs(a[i][i]) for i in range(3))):
            break
        _, p, q = off
        theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q])
        t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
        c = 1.0 / math.sqrt(t * t + 1.0)
        s = t * c
        for k in range(3):
            akp, akq = a[k][p], a[k][q]
            a[k][p], a[k][q] = c * akp - s * akq, s * akp + c * akq
        for k in range(3):
            apk, aqk = a[p][k], a[q][k]
            a[p][k], a[q][k] = c * apk - s * aqk, s * apk + c * aqk
        for k in range(3):
            vkp, vkq = v[k][p], v[k][q]
            v[k][p], v[k][q] = c * vkp - s * vkq, s * vkp + c * vkq
    return [a[i][i] for i in range(3)], v


def polar(m):
    """The orthogonal polar factor m (m^T m)^(-1/2) of a 3x3 matrix with det > 0."""
    values, vectors = jacobi_eigen(mat_mul(transpose(m), m))
    if min(values) <= 1e-18 * max(values):
        raise ValueError("the rotations are about fewer than two axes")
    inv_sqrt = [[sum(vectors[i][k] * vectors[j][k] / math.sqrt(values[k]) for k in range(3))
                 for j in range(3)] for i in range(3)]
    return mat_mul(m, inv_sqrt)


def solve3(a, b):
    """a x = b for a 3x3 matrix by Gaussian elimination with partial pivoting."""
    m = [a[i][:] + [b[i]] for i in range(3)]
    for c in range(3):
        p = max(range(c, 3), key=lambda r: abs(m[r][c]))
        if abs(m[p][c]) < 1e-15:
            raise ValueError("the translation is not observable")
        m[c], m[p] = m[p], m[c]
        for r in range(3):
            if r != c:
                f = m[r][c] / m[c][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [m[i][3] / m[i][i] for i in range(3)]


def pose(r, t):
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]


def park_martin(motions):
    """X of A X = X B from (A, B) motion pairs: Park & Martin's rotation, least-squares
    translation."""
    # Rotation: M = sum beta alpha^T, R = polar factor of M^T.
    m = [[0.0] * 3 for _ in range(3)]
    for a, b in motions:
        alpha, beta = rotation_vector(a), rotation_vector(b)
        for i in range(3):
            for j in range(3):
                m[i][j] += beta[i] * alpha[j]
    r = polar(transpose(m))
    # Translation: least squares on (R_A - I) t = R t_B - t_A.
    normal = [[0.0] * 3 for _ in range(3)]
    rhs = [0.0] * 3
    for a, b in motions:
        for k in range(3):  # row k of C = R_A - I and of d = R t_B - t_A
            c = [a[k][j] - (1.0 if k == j else 0.0) for j in range(3)]
            d = r[k][0] * b[0][3] + r[k][1] * b[1][3] + r[k][2] * b[2][3] - a[k][3]
            for i in range(3):
                rhs[i] += c[i] * d
                for j in range(3):
                    normal[i][j] += c[i] * c[j]
    return pose(r, solve3(normal, rhs))


def mean_pose(poses):
    """The chordal mean of rigid transforms."""
    s = [[sum(p[i][j] for p in poses) for j in range(3)] for i in range(3)]
    t = [sum(p[i][3] for p in poses) / len(poses) for i in range(3)]
    return pose(polar(s), t)


def calibrate(request):
    stations = [s for s in request["stations"] if s.get("cam_from_target") is not None]
    if len(stations) < 3:
        raise ValueError(f"{len(stations)} stations with a board pose; need 3")
    robot = [s["base_from_flange"] for s in stations]
    camera = [s["cam_from_target"] for s in stations]
    robot_inv, camera_inv = [inverse(t) for t in robot], [inverse(t) for t in camera]
    pairs = [(i, j) for i in range(len(stations)) for j in range(i + 1, len(stations))]
    if request.get("setup") == "eye-in-hand":
        # base_from_flange_i * X * cam_from_target_i = base_from_target for every station, so
        # (T_flange_base_j T_base_flange_i) X = X (T_cam_target_j T_target_cam_i), as OpenCV
        # pairs them.
        motions = [(rigid_mul(robot_inv[j], robot[i]), rigid_mul(camera[j], camera_inv[i]))
                   for i, j in pairs]
        flange_from_cam = park_martin(motions)
        per_station = [mat_mul(mat_mul(a, flange_from_cam), b) for a, b in zip(robot, camera)]
        return {"flange_from_cam": flange_from_cam, "base_from_target": mean_pose(per_station)}
    motions = [(rigid_mul(robot[j], robot_inv[i]), rigid_mul(camera[j], camera_inv[i]))
               for i, j in pairs]
    base_from_cam = park_martin(motions)
    # The board mounting: chordal mean of T_flange_base T_base_cam T_cam_target_i.
    per_station = [mat_mul(mat_mul(inverse(a), base_from_cam), b) for a, b in zip(robot, camera)]
    return {"base_from_cam": base_from_cam, "flange_from_target": mean_pose(per_station)}


def main():
    for line in sys.stdin:
        try:
            request = json.loads(line)
        except ValueError as e:
            request, response = {}, {"error": f"the request is not JSON: {e}"}
        else:
            try:
                response = calibrate(request)
            except (ValueError, KeyError, ZeroDivisionError) as e:
                response = {"error": str(e)}
        # Naming the trial lets handeye tell this answer from a stray line.
        if "trial" in request:
            response["trial"] = request["trial"]
        # stdout carries answers only, one line each, flushed; anything else goes to stderr.
        sys.stdout.write(json.dumps(response) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
