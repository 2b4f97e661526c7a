#!/usr/bin/env python3
"""handeye from Python, as a notebook would use it: run a scenario, look at the trials as arrays,
add your own method (a Python function), and calibrate your own poses. Run it from the
repository's root after `pip install ./python` (plus matplotlib for the figure, written to
out/first-steps.png):

    python examples/python/first_steps.py

Each step is a cell of its own in a notebook.
"""

import os

import numpy as np

import handeye

# 1. A scenario as a dict (or the path of a scenario file): the seed's reference cell, the
#    analytic observer at 0.3 px, 30 trials, three methods.
scenario = {
    "name": "first-steps",
    "trials": 30,
    "observer": "analytic",
    "methods": ["tsai-lenz", "park-martin", "ml-refine"],
    "analytic": {"pixel_sigma_px": 0.3},
}
result = handeye.run(scenario)
print(result)
for method in result.methods:
    rot = result.metric(method, "base_cam_rot_deg")
    trans = result.metric(method, "base_cam_trans_mm")
    print(f"{method:12s} median T_base_cam error {np.median(rot):.4f} deg, "
          f"{np.median(trans):.3f} mm")


# 2. Your own method: any function from the protocol's request (a dict with numpy arrays,
#    docs/external.md) to its answer. This one, a stand-in for your idea, takes Park-Martin's
#    T_flange_target (handeye.calibrate inside the method) and refits T_base_cam as the chordal
#    mean of the stations' own estimates of it.
def refit_camera(request):
    stations = [s for s in request["stations"] if s["cam_from_target"] is not None]
    robot = np.array([s["base_from_flange"] for s in stations])
    camera = np.array([s["cam_from_target"] for s in stations])
    park = handeye.calibrate(robot, camera, methods=["park-martin"], uncertainty_draws=0)
    answer = park["results"][0]
    flange_from_target = answer["flange_from_target"]
    estimates = [a @ flange_from_target @ np.linalg.inv(b) for a, b in zip(robot, camera)]
    u, _, vt = np.linalg.svd(sum(e[:3, :3] for e in estimates))
    base_from_cam = np.eye(4)
    base_from_cam[:3, :3] = u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt
    base_from_cam[:3, 3] = np.mean([e[:3, 3] for e in estimates], axis=0)
    return {"base_from_cam": base_from_cam, "flange_from_target": flange_from_target}


mine = handeye.run(scenario, methods={"refit-camera": refit_camera})
print("refit-camera median rotation error:",
      f"{np.median(mine.metric('refit-camera', 'base_cam_rot_deg')):.4f} deg")

# 3. Every trial as a table, where pandas is installed.
try:
    frame = mine.to_pandas()
    print(frame.groupby("method")["base_cam_trans_mm"].median())
except ImportError:
    pass

# 4. Your own pose data: (N, 4, 4) flange poses in the base and board poses in the camera.
rows = np.loadtxt("fixtures/opencv/e2h_n20_s1002.csv", delimiter=",", skiprows=1)
robot_rows, camera_rows = rows[:, 2:9], rows[:, 9:16]  # px py pz qw qx qy qz, metres
answer = handeye.calibrate(robot_rows, camera_rows)
for r in answer["results"][:3]:
    bound = r["uncertainty"]["bound_95"]
    print(f"{r['method']:16s} T_base_cam translation {r['base_from_cam'][:3, 3]} m, "
          f"95 % bound {bound['base_cam_trans_mm']:.2f} mm")

# 5. A figure of the trials (matplotlib, where installed).
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3))
    for method in mine.methods:
        ax.plot(np.sort(mine.metric(method, "base_cam_rot_deg")), label=method)
    ax.set_xlabel("trial (sorted)")
    ax.set_ylabel("T_base_cam rotation error (deg)")
    ax.legend()
    fig.tight_layout()
    os.makedirs("out", exist_ok=True)
    fig.savefig("out/first-steps.png", dpi=150)
    print("wrote out/first-steps.png")
except ImportError:
    pass
