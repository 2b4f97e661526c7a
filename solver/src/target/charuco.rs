//! A ChArUco board as OpenCV draws it (`cv2.aruco.CharucoBoard((squares_x, squares_y), square,
//! marker, dictionary)`, its default layout since OpenCV 4.6): a chessboard of
//! `squares_x` x `squares_y` squares, the top-left one black, an ArUco marker centred in every
//! white square, numbered row by row from the top left; its points are the inner corners with
//! OpenCV's ids (`row * (squares_x - 1) + col`, from the top left).
//!
//! OpenCV's board frame has x to the right and y down the printed board and z into it; a
//! handeye target's z faces the viewer, so the target frame is OpenCV's turned half a turn about
//! x and centred on the board: `x = X - W / 2`, `y = H / 2 - Y` (`W`, `H` the squares' field).

use calib_targets_charuco::Dictionary;

use super::InvalidTarget;
use crate::Board;

/// One of OpenCV's predefined marker dictionaries (`DICT_4X4_50` ... `DICT_7X7_1000`,
/// `DICT_ARUCO_ORIGINAL`, the AprilTag families), by its OpenCV name, with the same bit
/// patterns.
#[derive(Debug, Clone, Copy)]
pub struct MarkerDictionary(Dictionary);

impl Default for MarkerDictionary {
    /// `DICT_5X5_100`: 5 x 5 bits, enough codes for a board of 200 squares.
    fn default() -> Self {
        Self(calib_targets_charuco::builtins::DICT_5X5_100)
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for MarkerDictionary {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for MarkerDictionary {
    /// From OpenCV's name; an unknown name's error lists the known ones.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        Self::named(&name).map_err(serde::de::Error::custom)
    }
}

impl MarkerDictionary {
    /// The dictionary OpenCV names `name` (`DICT_6X6_250`), or an error naming the choices.
    pub fn named(name: &str) -> Result<Self, InvalidTarget> {
        calib_targets_charuco::builtins::builtin_dictionary(name)
            .map(Self)
            .ok_or_else(|| {
                InvalidTarget(format!(
                    "unknown marker dictionary {name:?}: expected one of OpenCV's predefined \
                     names, {}",
                    calib_targets_charuco::builtins::BUILTIN_DICTIONARY_NAMES.join(", ")
                ))
            })
    }

    /// OpenCV's name of the dictionary.
    pub fn name(&self) -> &'static str {
        self.0.name()
    }

    /// Bits along a marker's side inside its one-bit black border.
    pub fn marker_bits(&self) -> usize {
        self.0.marker_size()
    }

    /// The markers' codes by id: bit `row * bits + col` of a marker (rows down, columns to the
    /// right of the upright printed marker) is 1 where the cell is black.
    pub fn codes(&self) -> &'static [u64] {
        self.0.codes()
    }

    /// The crate's dictionary, for the detector.
    pub(crate) fn dictionary(&self) -> Dictionary {
        self.0
    }
}

impl PartialEq for MarkerDictionary {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

/// A ChArUco board (see the module's documentation for its layout and frame).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Charuco {
    /// Squares per row.
    pub squares_x: usize,
    /// Rows of squares.
    pub squares_y: usize,
    /// Side of a square, metres.
    pub square_m: f64,
    /// Side of a marker (its black border included), metres.
    pub marker_m: f64,
    /// The markers' dictionary.
    pub dictionary: MarkerDictionary,
}

/// Where a board point falls among the printed cells along one axis of OpenCV's board frame:
/// the square, and the cell within it (0 the white margin before the marker, 1 its border,
/// `2..bits + 2` its bits, `bits + 2` the border after, `bits + 3` the margin after).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellIndex {
    /// The square, from the board's left (x) or top (y); may lie off the field.
    pub square: i64,
    /// The cell within the square.
    pub cell: usize,
}

impl Charuco {
    /// Inner corners per row (`squares_x - 1`).
    pub fn inner_cols(&self) -> usize {
        self.squares_x.saturating_sub(1)
    }

    /// Rows of inner corners (`squares_y - 1`).
    pub fn inner_rows(&self) -> usize {
        self.squares_y.saturating_sub(1)
    }

    /// Half extents of the squares' field, metres.
    pub fn half_extents_m(&self) -> (f64, f64) {
        (
            0.5 * self.squares_x as f64 * self.square_m,
            0.5 * self.squares_y as f64 * self.square_m,
        )
    }

    /// The board model: the inner corners by OpenCV's id, in the target frame.
    pub fn model(&self) -> Board {
        let (hx, hy) = self.half_extents_m();
        let cols = self.inner_cols();
        let points = (0..cols * self.inner_rows())
            .map(|id| {
                let (col, row) = (id % cols + 1, id / cols + 1);
                nalgebra::Point3::new(
                    col as f64 * self.square_m - hx,
                    hy - row as f64 * self.square_m,
                    0.0,
                )
            })
            .collect();
        Board { points }
    }

    /// The point `(x, y)` of the target frame in OpenCV's board frame (from the top-left
    /// corner, y down), metres.
    pub fn opencv_xy(&self, x: f64, y: f64) -> (f64, f64) {
        let (hx, hy) = self.half_extents_m();
        (x + hx, hy - y)
    }

    /// The marker id on square `(i, j)` (from the top left), or `None` on a black square or off
    /// the field: white squares have `i + j` odd, numbered row by row.
    pub fn marker_at(&self, i: i64, j: i64) -> Option<usize> {
        let inside =
            (0..self.squares_x as i64).contains(&i) && (0..self.squares_y as i64).contains(&j);
        if !inside || (i + j) % 2 == 0 {
            return None;
        }
        let (i, j) = (i as usize, j as usize);
        Some(j / 2 * self.squares_x + (j % 2) * (self.squares_x / 2) + i / 2)
    }

    /// How many markers the board carries (its white squares).
    pub fn marker_count(&self) -> usize {
        self.squares_x * self.squares_y / 2
    }

    /// The cell holding the coordinate `t` (metres along one axis of OpenCV's board frame).
    pub fn cell_index(&self, t: f64) -> CellIndex {
        let square = (t / self.square_m).floor();
        let within = t - square * self.square_m;
        let bits = self.dictionary.marker_bits();
        let margin = 0.5 * (self.square_m - self.marker_m);
        let cell = if within < margin {
            0
        } else if within >= self.square_m - margin {
            bits + 3
        } else {
            let k = ((within - margin) / self.marker_m * (bits + 2) as f64).floor() as usize;
            1 + k.min(bits + 1)
        };
        CellIndex {
            square: square as i64,
            cell,
        }
    }

    /// Whether the cell at `x` and `y` (columns and rows, [`Charuco::cell_index`]) is black.
    pub fn cell_is_black(&self, x: CellIndex, y: CellIndex) -> bool {
        let (i, j) = (x.square, y.square);
        let inside =
            (0..self.squares_x as i64).contains(&i) && (0..self.squares_y as i64).contains(&j);
        if !inside {
            return false;
        }
        let Some(id) = self.marker_at(i, j) else {
            return true;
        };
        let bits = self.dictionary.marker_bits();
        let margin = |c: usize| c == 0 || c == bits + 3;
        let border = |c: usize| c == 1 || c == bits + 2;
        if margin(x.cell) || margin(y.cell) {
            false
        } else if border(x.cell) || border(y.cell) {
            true
        } else {
            let bit = (y.cell - 2) * bits + (x.cell - 2);
            (self.dictionary.codes()[id] >> bit) & 1 == 1
        }
    }

    /// Whether the target-frame point `(x, y)` (metres) is inked.
    pub fn inked(&self, x: f64, y: f64) -> bool {
        let (cx, cy) = self.opencv_xy(x, y);
        self.cell_is_black(self.cell_index(cx), self.cell_index(cy))
    }

    /// Checks the layout: at least 3 x 3 squares, a marker smaller than its square by a
    /// margin, a dictionary with a code for every white square.
    pub fn validate(&self) -> Result<(), InvalidTarget> {
        let sizes = self.square_m.is_finite() && self.square_m > 0.0 && self.marker_m > 0.0;
        if self.squares_x < 3 || self.squares_y < 3 || !sizes || self.marker_m >= self.square_m {
            return Err(InvalidTarget(format!(
                "ChArUco board of {} x {} squares, {} m squares, {} m markers: need at least 3 x \
                 3 squares and a marker smaller than its square",
                self.squares_x, self.squares_y, self.square_m, self.marker_m
            )));
        }
        let codes = self.dictionary.codes().len();
        if codes < self.marker_count() {
            return Err(InvalidTarget(format!(
                "ChArUco board of {} x {} squares needs {} markers; {} has {codes}",
                self.squares_x,
                self.squares_y,
                self.marker_count(),
                self.dictionary.name()
            )));
        }
        Ok(())
    }

    /// The detector's board: square counts and sizes in millimetres, OpenCV's layout.
    pub(crate) fn spec(&self) -> calib_targets_charuco::CharucoBoardSpec {
        calib_targets_charuco::CharucoBoardSpec::new(
            self.squares_y as u32,
            self.squares_x as u32,
            (self.square_m * 1e3) as f32,
            (self.marker_m / self.square_m) as f32,
            self.dictionary.dictionary(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn board() -> Charuco {
        Charuco {
            squares_x: 5,
            squares_y: 4,
            square_m: 0.04,
            marker_m: 0.03,
            dictionary: MarkerDictionary::named("DICT_4X4_50").expect("OpenCV's name"),
        }
    }

    #[test]
    fn markers_sit_on_white_squares_numbered_row_by_row() {
        let b = board();
        assert!(b.validate().is_ok());
        assert_eq!(b.marker_at(0, 0), None, "top-left square black");
        let ids: Vec<Option<usize>> = (0..5).map(|i| b.marker_at(i, 0)).collect();
        assert_eq!(ids, [None, Some(0), None, Some(1), None]);
        let ids: Vec<Option<usize>> = (0..5).map(|i| b.marker_at(i, 1)).collect();
        assert_eq!(ids, [Some(2), None, Some(3), None, Some(4)]);
        assert_eq!(b.marker_at(4, 3), Some(9));
        assert_eq!(b.marker_count(), 10);
        // The crate's board numbers them the same way.
        let crate_board = calib_targets_charuco::CharucoBoard::new(b.spec()).expect("valid");
        for (id, at) in crate_board.iter_marker_positions() {
            assert_eq!(
                b.marker_at(i64::from(at.u), i64::from(at.v)),
                Some(id as usize)
            );
        }
    }

    #[test]
    fn corners_are_opencvs_ids_in_the_turned_frame() {
        let b = board();
        let model = b.model();
        assert_eq!(model.points.len(), 12);
        // Corner 0 one square in from the top left: x = s - W/2, y = H/2 - s.
        assert!((model.points[0].x - (0.04 - 0.10)).abs() < 1e-12);
        assert!((model.points[0].y - (0.08 - 0.04)).abs() < 1e-12);
        assert!(
            (model.points[4].y - (0.08 - 0.08)).abs() < 1e-12,
            "id 4 on the second row"
        );
        let (cx, cy) = b.opencv_xy(model.points[5].x, model.points[5].y);
        assert!((cx - 0.08).abs() < 1e-12 && (cy - 0.08).abs() < 1e-12);
    }

    #[test]
    fn a_marker_is_its_border_and_its_code() {
        let b = board();
        // Square (1, 0) holds marker 0: margin 5 mm, cells of 5 mm (4 bits + 2 border).
        let at = |cx: f64, cy: f64| b.cell_is_black(b.cell_index(cx), b.cell_index(cy));
        assert!(!at(0.040 + 0.002, 0.020), "white margin");
        assert!(at(0.040 + 0.0075, 0.020), "left border");
        assert!(at(0.020, 0.020), "black square");
        let code = b.dictionary.codes()[0];
        for row in 0..4 {
            for col in 0..4 {
                let (cx, cy) = (
                    0.040 + 0.0125 + col as f64 * 0.005,
                    0.0125 + row as f64 * 0.005,
                );
                assert_eq!(
                    at(cx, cy),
                    (code >> (row * 4 + col)) & 1 == 1,
                    "bit {row} {col}"
                );
            }
        }
        assert!(!at(0.5, 0.02) && !at(-0.001, 0.02), "off the field");
    }

    #[test]
    fn bad_layouts_are_named() {
        let too_big = Charuco {
            marker_m: 0.04,
            ..board()
        };
        assert!(too_big.validate().is_err());
        let too_many = Charuco {
            squares_x: 12,
            squares_y: 10,
            ..board()
        };
        let error = too_many.validate().expect_err("60 markers, 50 codes");
        assert!(error.0.contains("DICT_4X4_50 has 50"), "{error}");
        let unknown = MarkerDictionary::named("DICT_4X4_51").expect_err("no such dictionary");
        assert!(unknown.0.contains("DICT_6X6_250"), "{unknown}");
    }
}
