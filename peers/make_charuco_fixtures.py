"""Writes fixtures/opencv-charuco: ChArUco boards as OpenCV draws them
(`cv2.aruco.CharucoBoard.generateImage`), the reference for handeye's ChArUco layout (solver
test `charuco_boards_are_drawn_as_opencv_draws_them`): the same squares, the same markers on
the same squares, the same bits.

Each board is drawn at a whole number of pixels per marker cell (no margin, one-bit borders),
so every pixel lies inside one printed cell; `boards.json` lists each board (squares, square
and marker in pixels, OpenCV's dictionary name) with its PNG.

Usage: python peers/make_charuco_fixtures.py --out fixtures/opencv-charuco
"""

import argparse
import json
import os

import cv2

# (squares_x, squares_y, square_px, marker_px, dictionary): marker cells of 8, 6 and 5 px.
BOARDS = [
    (10, 7, 70, 56, "DICT_5X5_100"),
    (5, 7, 48, 36, "DICT_4X4_50"),
    (11, 8, 60, 40, "DICT_6X6_250"),
    (6, 5, 81, 63, "DICT_7X7_50"),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    listed = []
    for squares_x, squares_y, square, marker, name in BOARDS:
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
        board = cv2.aruco.CharucoBoard((squares_x, squares_y), square, marker, dictionary)
        image = board.generateImage((squares_x * square, squares_y * square), marginSize=0,
                                    borderBits=1)
        png = f"{name.lower()}-{squares_x}x{squares_y}.png"
        cv2.imwrite(os.path.join(args.out, png), image)
        listed.append({"image": png, "squares_x": squares_x, "squares_y": squares_y,
                       "square_px": square, "marker_px": marker, "dictionary": name})
    with open(os.path.join(args.out, "boards.json"), "w") as f:
        json.dump({"opencv": cv2.__version__, "boards": listed}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
