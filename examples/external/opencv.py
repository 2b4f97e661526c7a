#!/usr/bin/env python3
"""OpenCV 5.x's hand-eye methods as handeye external methods (protocol version 1,
docs/external.md), one per process, selected by the first argument: tsai, park, horaud,
andreff, daniilidis (cv2.calibrateHandEye) or shah, li (cv2.calibrateRobotWorldHandEye).

Make its environment with examples/external/make-opencv-venv (OpenCV 5.1 and numpy from PyPI
into target/external-venv); scenarios/external/opencv.toml runs every method next to handeye's.

Eye-to-hand requests (no "setup" key): calibrateHandEye gets the inverted robot poses in its
gripper-to-base slots, so its cam-to-gripper output is T_base_cam; T_ee_target is then the
chordal mean of inv(T_base_flange_i) T_base_cam T_cam_target_i. calibrateRobotWorldHandEye gets
T_cam_target as world-to-camera and T_base_flange as base-to-gripper; its outputs are
inv(T_ee_target) and inv(T_base_cam).

Eye-in-hand requests ("setup": "eye-in-hand"), OpenCV's native use: calibrateHandEye gets
T_base_flange as gripper-to-base and T_cam_target as target-to-camera, and answers T_ee_cam;
T_base_target is the chordal mean of T_base_flange_i T_ee_cam T_cam_target_i.
calibrateRobotWorldHandEye gets T_cam_target as world-to-camera and inv(T_base_flange) as
base-to-gripper; its outputs are inv(T_base_target) and inv(T_ee_cam).
"""

import json
import sys

import cv2
import numpy as np

HAND_EYE = {
    "tsai": cv2.CALIB_HAND_EYE_TSAI,
    "park": cv2.CALIB_HAND_EYE_PARK,
    "horaud": cv2.CALIB_HAND_EYE_HORAUD,
    "andreff": cv2.CALIB_HAND_EYE_ANDREFF,
    "daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
}
ROBOT_WORLD = {
    "shah": cv2.CALIB_ROBOT_WORLD_HAND_EYE_SHAH,
    "li": cv2.CALIB_ROBOT_WORLD_HAND_EYE_LI,
}


def pose(r, t):
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = np.ravel(t)
    return m


def chordal_mean(poses):
    u, _, vt = np.linalg.svd(sum(p[:3, :3] for p in poses))
    r = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    return pose(r, np.mean([p[:3, 3] for p in poses], axis=0))


def calibrate(method, request):
    stations = [s for s in request["stations"] if s.get("cam_from_target") is not None]
    if len(stations) < 3:
        raise ValueError(f"{len(stations)} stations with a board pose; need 3")
    robot = [np.array(s["base_from_flange"], dtype=float) for s in stations]
    camera = [np.array(s["cam_from_target"], dtype=float) for s in stations]
    setup = request.get("setup", "eye-to-hand")
    if setup not in ("eye-to-hand", "eye-in-hand"):
        raise ValueError(f"unknown set-up {setup!r}")
    # OpenCV's gripper-to-base poses: the robot's eye-in-hand, their inverses eye-to-hand. Then
    # its camera-side answer is T_ee_cam or T_base_cam, and the board's is the chordal mean of
    # gripper_i * that * T_cam_target_i (T_base_target or T_ee_target).
    grippers = robot if setup == "eye-in-hand" else [np.linalg.inv(a) for a in robot]
    column = lambda t: np.ascontiguousarray(t[:3, 3].reshape(3, 1))
    rotation = lambda t: np.ascontiguousarray(t[:3, :3])
    if method in HAND_EYE:
        r, t = cv2.calibrateHandEye(
            [rotation(g) for g in grippers], [column(g) for g in grippers],
            [rotation(b) for b in camera], [column(b) for b in camera],
            method=HAND_EYE[method])
        of_camera = pose(r, t)
        of_board = chordal_mean([g @ of_camera @ b for g, b in zip(grippers, camera)])
    else:
        base_to_gripper = [np.linalg.inv(g) for g in grippers]
        r_bw, t_bw, r_gc, t_gc = cv2.calibrateRobotWorldHandEye(
            [rotation(b) for b in camera], [column(b) for b in camera],
            [rotation(a) for a in base_to_gripper], [column(a) for a in base_to_gripper],
            method=ROBOT_WORLD[method])
        of_camera = np.linalg.inv(pose(r_gc, t_gc))
        of_board = np.linalg.inv(pose(r_bw, t_bw))
    if not (np.all(np.isfinite(of_camera)) and np.all(np.isfinite(of_board))):
        raise ValueError("OpenCV returned a non-finite answer")
    names = (("flange_from_cam", "base_from_target") if setup == "eye-in-hand"
             else ("base_from_cam", "flange_from_target"))
    return {names[0]: of_camera.tolist(), names[1]: of_board.tolist()}


def main():
    method = sys.argv[1] if len(sys.argv) > 1 else ""
    if method not in HAND_EYE and method not in ROBOT_WORLD:
        sys.exit(f"usage: opencv.py {{{','.join([*HAND_EYE, *ROBOT_WORLD])}}}")
    for line in sys.stdin:
        try:
            request = json.loads(line)
        except ValueError as e:
            request, response = {}, {"error": f"the request is not JSON: {e}"}
        else:
            try:
                response = calibrate(method, request)
            except (ValueError, KeyError, cv2.error) as e:
                response = {"error": str(e)}
        # Naming the trial lets handeye tell this answer from a stray line.
        if "trial" in request:
            response["trial"] = request["trial"]
        sys.stdout.write(json.dumps(response) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
