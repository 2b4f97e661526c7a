#!/usr/bin/env python3
"""OpenCV 5.x's board detectors as a handeye external detector (the detector protocol,
docs/external.md "Detectors under test"): findChessboardCornersSB with CALIB_CB_ACCURACY for a
chessboard, cv2.aruco.CharucoDetector for a ChArUco board. A dot board is answered with an
error (OpenCV's circle grid has no marker dots).

handeye writes one request per line on stdin, a JSON object with the image's path ("image", an
8- or 16-bit PNG), its "trial", "station" and "camera", and the "board" (handeye's target:
"kind" and its layout in metres); this client answers one line on stdout:
{"trial", "station", "camera", "points": [{"id": handeye's id, "pixel": [x, y]}]} (pixels
with (0, 0) at the centre of the top-left pixel, as OpenCV's), or {"error": "text"}.

A ChArUco board's ids are OpenCV's and handeye's alike. A chessboard's corners come in
OpenCV's order, which may start at either end and run either way: of the four orders, the
one whose labels turn the board's front face the right way round (handeye's target frame has
z towards the camera) and put a black square beside corner 0 (as handeye's chessboard has)
gives handeye's ids.

In a scenario file (examples/external/make-opencv-venv makes the environment):

    detector = "opencv"

    [[external_detector]]
    name = "opencv"
    command = ["../../target/external-venv/bin/python", "../../examples/external/opencv_detector.py"]
"""

import json
import sys

import cv2
import numpy as np


def read_gray(path):
    """The image as 8-bit gray (a 16-bit image scaled down)."""
    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ValueError(f"cannot read {path}")
    if image.dtype == np.uint16:
        image = cv2.convertScaleAbs(image, alpha=255.0 / 65535.0)
    return image


def apply(h, x, y):
    p = h @ np.array([x, y, 1.0])
    return p[:2] / p[2]


def chessboard_ids(gray, corners, cols, rows):
    """handeye's ids of OpenCV's chessboard corners (in OpenCV's order), or None."""
    grid = corners.reshape(rows, cols, 2)
    labels = np.array([(c, r) for r in range(rows) for c in range(cols)], dtype=np.float64)
    for flip_rows in (False, True):
        for flip_cols in (False, True):
            # OpenCV's corner k at label (c, r) of this order.
            order = np.arange(rows * cols).reshape(rows, cols)
            if flip_rows:
                order = order[::-1]
            if flip_cols:
                order = order[:, ::-1]
            pixels = grid.reshape(-1, 2)[order.reshape(-1)].astype(np.float64)
            h, _ = cv2.findHomography(labels, pixels)
            if h is None:
                continue
            centre = ((cols - 1) / 2, (rows - 1) / 2)
            e = 1e-3
            dx = (apply(h, centre[0] + e, centre[1]) - apply(h, centre[0] - e, centre[1])) / (2 * e)
            dy = (apply(h, centre[0], centre[1] + e) - apply(h, centre[0], centre[1] - e)) / (2 * e)
            if dx[0] * dy[1] - dx[1] * dy[0] > 0:
                continue  # the front face mirrored
            black, white = [], []
            for r in range(rows - 1):
                for c in range(cols - 1):
                    x, y = np.rint(apply(h, c + 0.5, r + 0.5)).astype(int)
                    if 0 <= x < gray.shape[1] and 0 <= y < gray.shape[0]:
                        # Square (c + 1, r + 1) of handeye's board: black where c + r is even.
                        (black if (c + r) % 2 == 0 else white).append(float(gray[y, x]))
            if black and white and np.mean(black) < np.mean(white):
                ids = np.empty(rows * cols, dtype=int)
                ids[order.reshape(-1)] = np.arange(rows * cols)
                return ids
    return None


def detect(request):
    board = request["board"]
    gray = read_gray(request["image"])
    kind = board["kind"]
    if kind == "chessboard":
        cols, rows = board["cols"], board["rows"]
        ok, corners = cv2.findChessboardCornersSB(
            gray, (cols, rows), flags=cv2.CALIB_CB_ACCURACY + cv2.CALIB_CB_NORMALIZE_IMAGE
        )
        if not ok:
            raise ValueError("findChessboardCornersSB found no chessboard")
        corners = corners.reshape(-1, 2)
        ids = chessboard_ids(gray, corners, cols, rows)
        if ids is None:
            raise ValueError("the chessboard's orientation could not be told")
        return [{"id": int(i), "pixel": [float(x), float(y)]} for i, (x, y) in zip(ids, corners)]
    if kind == "charuco":
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, board["dictionary"]))
        charuco = cv2.aruco.CharucoBoard(
            (board["squares_x"], board["squares_y"]), board["square_m"], board["marker_m"],
            dictionary,
        )
        corners, ids, _, _ = cv2.aruco.CharucoDetector(charuco).detectBoard(gray)
        if ids is None or len(ids) == 0:
            raise ValueError("CharucoDetector found no corner")
        return [
            {"id": int(i), "pixel": [float(x), float(y)]}
            for i, (x, y) in zip(ids.reshape(-1), corners.reshape(-1, 2))
        ]
    raise ValueError(f"{kind} boards: this client detects chessboards and ChArUco boards")


def main():
    for line in sys.stdin:
        request = json.loads(line)
        address = {k: request.get(k) for k in ("trial", "station", "camera")}
        try:
            answer = {**address, "points": detect(request)}
        except Exception as e:  # the station is lost with the reason, the process lives on
            answer = {**address, "error": str(e)}
        sys.stdout.write(json.dumps(answer) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
