"""Shiu & Ahmad (1989) in the eye-to-hand pairing, written from the paper's equations with numpy
alone: an implementation independent of handeye's Rust one (`solver/src/methods/shiu_ahmad.rs`)
that the noisy fixtures check it against.

Conventions as in common.py. Motions of stations i < j (OpenCV's order and direction):
A = T_base_ee_j inv(T_base_ee_i) (flange motion in the base), B = T_cam_target_j
inv(T_cam_target_i) (board motion in the camera); A X = X B with X = T_base_cam.

Each rotating motion fixes R_X up to a rotation about the axis k_A of A (the paper's eq. 10):
R_X = Rot(k_A, beta) R_0 with any R_0 taking k_B onto k_A, which is affine in
(cos beta, sin beta): R_X = k k^T R_0 + cos(beta) (I - k k^T) R_0 + sin(beta) [k]x R_0. The nine
entries of R_X and every motion's (cos, sin) pair are the unknowns of one linear least-squares
system (the paper equates the motions' candidates; carrying R_X explicitly is the same constraint
set). Here each motion's pair is eliminated by projecting onto the complement of its two basis
matrices (numpy's least squares per motion, no closed form), small sets are also solved densely
as a check, R_X is the nearest rotation (SVD), and t_X follows from (R_A - I) t_X = R_X t_B - t_A.
"""

import numpy as np

from common import pose, rotation_from_vector


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def axis_angle(r):
    """Unit axis and angle in [0, pi] of a rotation matrix (None axis for the identity)."""
    angle = np.arccos(np.clip((np.trace(r) - 1) / 2, -1.0, 1.0))
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if np.linalg.norm(v) < 1e-12 and angle > 3.0:
        # A half turn: the axis from the symmetric part.
        s = (r + np.eye(3)) / 2
        k = s[:, np.argmax(np.diag(s))]
        return k / np.linalg.norm(k), angle
    n = np.linalg.norm(v)
    return (v / n if n > 0 else None), angle


def motions(robot, camera):
    """(A, B) for every station pair i < j, in OpenCV's order."""
    out = []
    for i in range(len(robot)):
        for j in range(i + 1, len(robot)):
            out.append((robot[j] @ np.linalg.inv(robot[i]), camera[j] @ np.linalg.inv(camera[i])))
    return out


def nearest_rotation(m):
    u, _, vt = np.linalg.svd(m)
    return u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt


def shiu_ahmad(robot, camera, min_rotation_deg=0.5, dense_check=True):
    """T_base_cam (4x4) from measured T_base_ee and T_cam_target lists."""
    pairs = motions(robot, camera)
    blocks = []  # (F, P, Q) as 9-vectors (column-major vec)
    for a, b in pairs:
        ka, angle = axis_angle(a[:3, :3])
        kb, _ = axis_angle(b[:3, :3])
        if ka is None or kb is None or angle <= np.radians(min_rotation_deg):
            continue
        cross = np.cross(kb, ka)
        r0 = rotation_from_vector(
            cross / np.linalg.norm(cross) * np.arctan2(np.linalg.norm(cross), kb @ ka)
        ) if np.linalg.norm(cross) > 1e-12 else np.eye(3)
        kk = np.outer(ka, ka)
        vec = lambda m: m.reshape(-1, order="F")
        blocks.append((vec(kk @ r0), vec((np.eye(3) - kk) @ r0), vec(skew(ka) @ r0)))
    if len(blocks) < 2:
        raise ValueError("Shiu-Ahmad needs two rotating motions")
    # min over (c, s) of |x - F - c P - s Q|^2 leaves |(I - Pi)(x - F)|^2 with Pi the projector
    # onto span(P, Q); summing over motions gives (sum (I - Pi)) x = sum (I - Pi) F.
    normal = np.zeros((9, 9))
    rhs = np.zeros(9)
    for f, p, q in blocks:
        basis = np.column_stack([p, q])
        projector = basis @ np.linalg.pinv(basis)
        complement = np.eye(9) - projector
        normal += complement
        rhs += complement @ f
    x = np.linalg.solve(normal, rhs)
    if dense_check and len(blocks) <= 60:
        # The unreduced system, solved densely: the same x.
        m = len(blocks)
        big = np.zeros((9 * m, 9 + 2 * m))
        right = np.zeros(9 * m)
        for k, (f, p, q) in enumerate(blocks):
            big[9 * k:9 * k + 9, :9] = np.eye(9)
            big[9 * k:9 * k + 9, 9 + 2 * k] = -p
            big[9 * k:9 * k + 9, 10 + 2 * k] = -q
            right[9 * k:9 * k + 9] = f
        dense = np.linalg.lstsq(big, right, rcond=None)[0][:9]
        assert np.abs(dense - x).max() < 1e-9, np.abs(dense - x).max()
    r = nearest_rotation(x.reshape(3, 3, order="F"))
    lhs = np.vstack([a[:3, :3] - np.eye(3) for a, _ in pairs])
    b = np.concatenate([r @ bm[:3, 3] - a[:3, 3] for a, bm in pairs])
    t = np.linalg.lstsq(lhs, b, rcond=None)[0]
    return pose(r, t)
