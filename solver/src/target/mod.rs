//! The calibration target: which printed pattern it is, its model points by id (the target
//! frame, metres, plane z = 0, centred on the origin), its extent and its checks. The renderer,
//! the detectors, the noise model, the scenario checks and the CLI all take a [`Target`].

mod charuco;

pub use charuco::{CellIndex, Charuco, MarkerDictionary};

use crate::Board;

/// Why a board layout is unusable: what is wrong and what a usable one needs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid board: {0}")]
pub struct InvalidTarget(pub String);

/// The layout of a dot board, in the target frame (metres, plane z = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DotGrid {
    /// Dots per row.
    pub cols: usize,
    /// Rows of dots.
    pub rows: usize,
    /// Centre-to-centre spacing, metres.
    pub pitch_m: f64,
    /// Radius of an ordinary dot, metres.
    pub dot_radius_m: f64,
    /// Radius of the three marker dots (ids 0, 1 and `cols`), metres.
    pub marker_radius_m: f64,
}

impl DotGrid {
    /// The reference board: 11 x 8 dots at 30 mm pitch, 7.5 mm dots, 10.5 mm markers.
    pub fn reference() -> Self {
        Self {
            cols: 11,
            rows: 8,
            pitch_m: 0.030,
            dot_radius_m: 0.0075,
            marker_radius_m: 0.0105,
        }
    }

    /// The marker dot ids: the corner, its neighbour along +x, its neighbour along +y.
    pub fn markers(&self) -> [usize; 3] {
        [0, 1, self.cols]
    }

    /// The radius of dot `id`, metres.
    pub fn radius_m(&self, id: usize) -> f64 {
        if self.markers().contains(&id) {
            self.marker_radius_m
        } else {
            self.dot_radius_m
        }
    }

    /// The board model: the dot centres by id.
    pub fn model(&self) -> Board {
        Board::grid(self.cols, self.rows, self.pitch_m)
    }

    /// Checks that the layout is usable: at least 3 x 3 dots, markers larger than dots, and dots
    /// that do not touch.
    pub fn validate(&self) -> Result<(), InvalidTarget> {
        let ok = self.cols >= 3
            && self.rows >= 3
            && self.pitch_m > 0.0
            && self.dot_radius_m > 0.0
            && self.marker_radius_m > 1.2 * self.dot_radius_m
            && self.marker_radius_m < 0.45 * self.pitch_m
            && self.pitch_m.is_finite();
        if ok {
            Ok(())
        } else {
            Err(InvalidTarget(format!(
                "{self:?}: need at least 3 x 3 dots, marker radius over 1.2x the dot radius and \
                 under 0.45x the pitch"
            )))
        }
    }
}

/// A chessboard: `cols` x `rows` inner corners (the points, `id = row * cols + col` at the
/// position of [`Board::grid`] with the square as the pitch) among `(cols + 1) x (rows + 1)`
/// squares, the square at the most negative x and y black (as OpenCV draws one). One of
/// `cols`, `rows` even and the other odd, so that a half turn of the board does not look the
/// same: the corner point 0 is then the one whose corner square is black.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Chessboard {
    /// Inner corners per row.
    pub cols: usize,
    /// Rows of inner corners.
    pub rows: usize,
    /// Side of a square, metres.
    pub square_m: f64,
}

impl Chessboard {
    /// The board model: the inner corners by id.
    pub fn model(&self) -> Board {
        Board::grid(self.cols, self.rows, self.square_m)
    }

    /// Half extents of the squares' field (the outer squares' outer edges), metres.
    pub fn half_extents_m(&self) -> (f64, f64) {
        (
            0.5 * (self.cols + 1) as f64 * self.square_m,
            0.5 * (self.rows + 1) as f64 * self.square_m,
        )
    }

    /// The square `(i, j)` (columns from the most negative x, rows from the most negative y,
    /// `0..=cols` and `0..=rows`) holding the board point `(x, y)`, metres; `None` off the
    /// squares' field.
    pub fn square_at(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let (hx, hy) = self.half_extents_m();
        let (i, j) = (
            ((x + hx) / self.square_m).floor(),
            ((y + hy) / self.square_m).floor(),
        );
        let inside = (0.0..=self.cols as f64).contains(&i) && (0.0..=self.rows as f64).contains(&j);
        inside.then_some((i as usize, j as usize))
    }

    /// Whether square `(i, j)` is black: `i + j` even.
    pub fn is_black(i: usize, j: usize) -> bool {
        (i + j).is_multiple_of(2)
    }

    /// Checks the layout: at least 3 x 3 inner corners, one count even and one odd, a
    /// positive finite square.
    pub fn validate(&self) -> Result<(), InvalidTarget> {
        let ok = self.cols >= 3
            && self.rows >= 3
            && !(self.cols + self.rows).is_multiple_of(2)
            && self.square_m > 0.0
            && self.square_m.is_finite();
        if ok {
            Ok(())
        } else {
            Err(InvalidTarget(format!(
                "chessboard of {} x {} inner corners, {} m squares: need at least 3 x 3 inner \
                 corners, one count even and the other odd (else a half turn of the board looks \
                 the same), and a positive square",
                self.cols, self.rows, self.square_m
            )))
        }
    }
}

/// A calibration target: the seed's dot board, a chessboard or a ChArUco board.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case"))]
pub enum Target {
    /// Dark dots on a light plate, three larger marker dots fixing the orientation.
    Dots(DotGrid),
    /// A chessboard; its points are the inner corners.
    Chessboard(Chessboard),
    /// A ChArUco board as OpenCV draws it; its points are the inner corners, OpenCV's ids.
    Charuco(Charuco),
}

impl Target {
    /// The reference target: the seed's dot board ([`DotGrid::reference`]).
    pub fn reference() -> Self {
        Self::Dots(DotGrid::reference())
    }

    /// The target's name in files and messages: `dots`, `chessboard` or `charuco`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Dots(_) => "dots",
            Self::Chessboard(_) => "chessboard",
            Self::Charuco(_) => "charuco",
        }
    }

    /// The board model: the points by id, target frame, metres.
    pub fn model(&self) -> Board {
        match self {
            Self::Dots(grid) => grid.model(),
            Self::Chessboard(board) => board.model(),
            Self::Charuco(board) => board.model(),
        }
    }

    /// How many points the target has.
    pub fn point_count(&self) -> usize {
        match self {
            Self::Dots(grid) => grid.cols * grid.rows,
            Self::Chessboard(board) => board.cols * board.rows,
            Self::Charuco(board) => board.inner_cols() * board.inner_rows(),
        }
    }

    /// The points' spacing along a row, metres: the dot pitch or the square.
    pub fn pitch_m(&self) -> f64 {
        match self {
            Self::Dots(grid) => grid.pitch_m,
            Self::Chessboard(board) => board.square_m,
            Self::Charuco(board) => board.square_m,
        }
    }

    /// Half extents of what is printed around the outermost points, metres: the dots' outer
    /// centres, or the squares' field (a plate's border is measured from here).
    pub fn half_extents_m(&self) -> (f64, f64) {
        match self {
            Self::Dots(grid) => (
                0.5 * (grid.cols as f64 - 1.0) * grid.pitch_m,
                0.5 * (grid.rows as f64 - 1.0) * grid.pitch_m,
            ),
            Self::Chessboard(board) => board.half_extents_m(),
            Self::Charuco(board) => board.half_extents_m(),
        }
    }

    /// Checks that the layout is usable ([`DotGrid::validate`], [`Chessboard::validate`],
    /// [`Charuco::validate`]).
    pub fn validate(&self) -> Result<(), InvalidTarget> {
        match self {
            Self::Dots(grid) => grid.validate(),
            Self::Chessboard(board) => board.validate(),
            Self::Charuco(board) => board.validate(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chessboard_squares_alternate_from_a_black_corner() {
        let board = Chessboard {
            cols: 9,
            rows: 6,
            square_m: 0.03,
        };
        assert!(board.validate().is_ok());
        let (hx, hy) = board.half_extents_m();
        assert_eq!((hx, hy), (0.15, 0.105));
        let corner = board.square_at(-hx + 0.001, -hy + 0.001);
        assert_eq!(corner, Some((0, 0)));
        assert!(Chessboard::is_black(0, 0) && !Chessboard::is_black(1, 0));
        assert_eq!(board.square_at(hx - 0.001, hy - 0.001), Some((9, 6)));
        assert_eq!(board.square_at(hx + 0.001, 0.0), None);
        // Point 0, the corner nearest the black corner square, at the board's -x, -y.
        let model = board.model();
        assert_eq!(model.points.len(), 54);
        assert!((model.points[0].x + hx - 0.03).abs() < 1e-12);
        assert!((model.points[0].y + hy - 0.03).abs() < 1e-12);
        let square = Chessboard {
            cols: 7,
            rows: 7,
            ..board
        };
        assert!(square.validate().is_err(), "a half turn looks the same");
    }
}
