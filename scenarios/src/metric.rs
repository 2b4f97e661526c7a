//! What a trial measures per method ([`Metric`]) and what is summarised over trials
//! ([`Statistic`]): each with the one name every output spells it with (CSV columns, JSON keys,
//! threshold keys), its unit, a label for tables and plots, and the digits tables print.

use handeye_solver::{PoseErrors, SetUp, SolutionSigma};

use crate::stats::Summary;

/// A quantity measured for each method in each trial. The four transform errors are those of
/// the set-up's unknowns in the eye-to-hand form (eye-in-hand: `base_from_cam` is
/// `flange_from_cam`, `flange_from_target` is `base_from_target`); [`Metric::name`] spells them
/// for the set-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Metric {
    /// Rotation error of the estimated `T_base_cam` (`base_from_cam`), degrees.
    BaseCamRot,
    /// Translation error of `T_base_cam` (the camera position in the base), millimetres.
    BaseCamTrans,
    /// Rotation error of `T_flange_target` (`flange_from_target`), degrees.
    FlangeTargetRot,
    /// Translation error of `T_flange_target`, millimetres.
    FlangeTargetTrans,
    /// The seed's eq. (12) positioning test: mean distance of the test points at the
    /// calibration orientation, millimetres.
    Positioning,
    /// The same at varied orientations, millimetres.
    PositioningVaried,
    /// The positioning test with noise-free test observations (the calibration's own share),
    /// calibration orientation, millimetres.
    CalibrationPositioning,
    /// The same at varied orientations, millimetres.
    CalibrationPositioningVaried,
}

/// The physical unit of a metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Degrees.
    Deg,
    /// Millimetres.
    Mm,
}

impl Unit {
    /// Its symbol, as in names and axis labels.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Deg => "deg",
            Unit::Mm => "mm",
        }
    }

    /// The axis label of a plot of medians in this unit.
    pub fn median_axis(self) -> &'static str {
        match self {
            Unit::Deg => "median error (deg)",
            Unit::Mm => "median error (mm)",
        }
    }
}

/// How many metrics there are.
pub const METRIC_COUNT: usize = 8;

/// One value per metric, in [`Metric::ALL`] order (index with [`Metric::index`]).
pub type PerMetric<T> = [T; METRIC_COUNT];

impl Metric {
    /// Every metric, in the order of every output.
    pub const ALL: PerMetric<Metric> = [
        Metric::BaseCamRot,
        Metric::BaseCamTrans,
        Metric::FlangeTargetRot,
        Metric::FlangeTargetTrans,
        Metric::Positioning,
        Metric::PositioningVaried,
        Metric::CalibrationPositioning,
        Metric::CalibrationPositioningVaried,
    ];

    /// The one name of the metric in every output and in scenario thresholds of `setup`; it
    /// ends in the unit. The transform errors are named for the set-up's unknowns: eye-to-hand
    /// `base_cam_rot_deg`, ..., eye-in-hand `flange_cam_rot_deg`, ..., `base_target_trans_mm`
    /// (the camera's unknown first, as in the eye-to-hand form the runner solves).
    pub fn name(self, setup: SetUp) -> &'static str {
        match (setup, self) {
            (SetUp::EyeToHand, Metric::BaseCamRot) => "base_cam_rot_deg",
            (SetUp::EyeToHand, Metric::BaseCamTrans) => "base_cam_trans_mm",
            (SetUp::EyeToHand, Metric::FlangeTargetRot) => "flange_target_rot_deg",
            (SetUp::EyeToHand, Metric::FlangeTargetTrans) => "flange_target_trans_mm",
            (SetUp::EyeInHand, Metric::BaseCamRot) => "flange_cam_rot_deg",
            (SetUp::EyeInHand, Metric::BaseCamTrans) => "flange_cam_trans_mm",
            (SetUp::EyeInHand, Metric::FlangeTargetRot) => "base_target_rot_deg",
            (SetUp::EyeInHand, Metric::FlangeTargetTrans) => "base_target_trans_mm",
            (_, Metric::Positioning) => "positioning_mm",
            (_, Metric::PositioningVaried) => "positioning_varied_mm",
            (_, Metric::CalibrationPositioning) => "calibration_positioning_mm",
            (_, Metric::CalibrationPositioningVaried) => "calibration_positioning_varied_mm",
        }
    }

    /// The metric of that name in `setup`.
    pub fn from_name(name: &str, setup: SetUp) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name(setup) == name)
    }

    /// Every name in `setup`, comma-separated (for messages).
    pub fn names(setup: SetUp) -> String {
        Self::ALL.map(|m| m.name(setup)).join(", ")
    }

    /// Its position in [`Metric::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its unit.
    pub fn unit(self) -> Unit {
        match self {
            Metric::BaseCamRot | Metric::FlangeTargetRot => Unit::Deg,
            _ => Unit::Mm,
        }
    }

    /// A short heading for a table column (with the unit), in `setup`.
    pub fn heading(self, setup: SetUp) -> &'static str {
        match (setup, self) {
            (SetUp::EyeToHand, Metric::BaseCamRot) => "T_base_cam rot deg",
            (SetUp::EyeToHand, Metric::BaseCamTrans) => "T_base_cam trans mm",
            (SetUp::EyeToHand, Metric::FlangeTargetRot) => "T_flange_target rot deg",
            (SetUp::EyeToHand, Metric::FlangeTargetTrans) => "T_flange_target trans mm",
            (SetUp::EyeInHand, Metric::BaseCamRot) => "T_flange_cam rot deg",
            (SetUp::EyeInHand, Metric::BaseCamTrans) => "T_flange_cam trans mm",
            (SetUp::EyeInHand, Metric::FlangeTargetRot) => "T_base_target rot deg",
            (SetUp::EyeInHand, Metric::FlangeTargetTrans) => "T_base_target trans mm",
            (_, Metric::Positioning) => "positioning mm",
            (_, Metric::PositioningVaried) => "positioning, varied mm",
            (_, Metric::CalibrationPositioning) => "calibration-only mm",
            (_, Metric::CalibrationPositioningVaried) => "calibration-only, varied mm",
        }
    }

    /// What it is in words, the symbol after them, for plot titles and report headings (no
    /// unit), in `setup`.
    pub fn label(self, setup: SetUp) -> &'static str {
        match (setup, self) {
            (SetUp::EyeToHand, Metric::BaseCamRot) => {
                "camera in the base T_base_cam: rotation error"
            }
            (SetUp::EyeToHand, Metric::BaseCamTrans) => {
                "camera in the base T_base_cam: translation error"
            }
            (SetUp::EyeToHand, Metric::FlangeTargetRot) => {
                "board on the flange T_flange_target: rotation error"
            }
            (SetUp::EyeToHand, Metric::FlangeTargetTrans) => {
                "board on the flange T_flange_target: translation error"
            }
            (SetUp::EyeInHand, Metric::BaseCamRot) => {
                "camera on the flange T_flange_cam: rotation error"
            }
            (SetUp::EyeInHand, Metric::BaseCamTrans) => {
                "camera on the flange T_flange_cam: translation error"
            }
            (SetUp::EyeInHand, Metric::FlangeTargetRot) => {
                "board in the base T_base_target: rotation error"
            }
            (SetUp::EyeInHand, Metric::FlangeTargetTrans) => {
                "board in the base T_base_target: translation error"
            }
            (_, Metric::Positioning) => "positioning error, calibration orientation",
            (_, Metric::PositioningVaried) => "positioning error, varied orientations",
            (_, Metric::CalibrationPositioning) => "calibration-only positioning error",
            (_, Metric::CalibrationPositioningVaried) => {
                "calibration-only positioning error, varied orientations"
            }
        }
    }

    /// Decimals a table prints a median with: 0.1 mdeg for rotations, 1 um for distances.
    pub fn digits(self) -> usize {
        match self.unit() {
            Unit::Deg => 4,
            Unit::Mm => 3,
        }
    }

    /// The value of this metric in `errors`, where it is one of the four transform errors.
    pub fn of_errors(self, errors: &PoseErrors) -> Option<f64> {
        match self {
            Metric::BaseCamRot => Some(errors.base_cam_rot_deg),
            Metric::BaseCamTrans => Some(errors.base_cam_trans_mm),
            Metric::FlangeTargetRot => Some(errors.flange_target_rot_deg),
            Metric::FlangeTargetTrans => Some(errors.flange_target_trans_mm),
            _ => None,
        }
    }

    /// The Cramer-Rao bound's value for this metric, where the bound covers it (the four
    /// transform errors).
    pub fn bound(self, sigma: &SolutionSigma) -> Option<f64> {
        match self {
            Metric::BaseCamRot => Some(sigma.base_cam_rot_deg),
            Metric::BaseCamTrans => Some(sigma.base_cam_trans_mm),
            Metric::FlangeTargetRot => Some(sigma.flange_target_rot_deg),
            Metric::FlangeTargetTrans => Some(sigma.flange_target_trans_mm),
            _ => None,
        }
    }
}

/// A statistic of a metric over the trials that produced it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Statistic {
    /// The median.
    Median,
    /// The arithmetic mean.
    Mean,
    /// The 90th percentile.
    P90,
    /// The largest value.
    Max,
}

impl Statistic {
    /// Every statistic a threshold may limit.
    pub const ALL: [Statistic; 4] = [
        Statistic::Median,
        Statistic::Mean,
        Statistic::P90,
        Statistic::Max,
    ];

    /// Its name in threshold keys and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Median => "median",
            Statistic::Mean => "mean",
            Statistic::P90 => "p90",
            Statistic::Max => "max",
        }
    }

    /// The statistic of that name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Every name, comma-separated (for messages).
    pub fn names() -> String {
        Self::ALL.map(Statistic::name).join(", ")
    }

    /// Its value in `summary`.
    pub fn of(self, summary: &Summary) -> f64 {
        match self {
            Statistic::Median => summary.median,
            Statistic::Mean => summary.mean,
            Statistic::P90 => summary.p90,
            Statistic::Max => summary.max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_end_in_the_unit() {
        for setup in SetUp::ALL {
            for (k, m) in Metric::ALL.into_iter().enumerate() {
                assert_eq!(m.index(), k);
                assert_eq!(Metric::from_name(m.name(setup), setup), Some(m));
                assert!(m.name(setup).ends_with(&format!("_{}", m.unit().symbol())));
                assert!(m.heading(setup).ends_with(m.unit().symbol()));
                // One spelling per quantity: the solver's names for the set-up's errors.
                assert_eq!(
                    m.name(setup),
                    setup.error_name(m.name(SetUp::EyeToHand)),
                    "{m:?}"
                );
            }
        }
        assert_eq!(
            Metric::from_name("base_cam_rot_deg", SetUp::EyeInHand),
            None
        );
        for s in Statistic::ALL {
            assert_eq!(Statistic::from_name(s.name()), Some(s));
        }
        assert_eq!(Metric::from_name("rotation_error", SetUp::EyeToHand), None);
        assert_eq!(Statistic::from_name("p95"), None);
    }
}
