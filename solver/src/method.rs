//! The names of the crate's methods and the settings they share.

use std::fmt;
use std::str::FromStr;

use crate::motion::PairPolicy;
use crate::refine::RefineOptions;
use crate::seed::SeedOptions;

/// Every hand-eye method of the crate, named as on the command line and in files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// `xie-peng`: the literal seed method (eqs. 9 and 11).
    XiePeng,
    /// `xie-peng-ls`: the corrected seed method (Kabsch rotation, joint linear translation).
    XiePengLs,
    /// `tsai-lenz`: Tsai & Lenz 1989, AX=XB (OpenCV's `CALIB_HAND_EYE_TSAI`).
    TsaiLenz,
    /// `shiu-ahmad`: Shiu & Ahmad 1989, AX=XB.
    ShiuAhmad,
    /// `park-martin`: Park & Martin 1994, AX=XB (OpenCV's `CALIB_HAND_EYE_PARK`).
    ParkMartin,
    /// `horaud-dornaika`: Horaud & Dornaika 1995, AX=XB (OpenCV's `CALIB_HAND_EYE_HORAUD`).
    HoraudDornaika,
    /// `daniilidis`: Daniilidis 1999, AX=XB by dual quaternions (OpenCV's
    /// `CALIB_HAND_EYE_DANIILIDIS`).
    Daniilidis,
    /// `andreff`: Andreff et al. 2001, AX=XB by Kronecker products (OpenCV's
    /// `CALIB_HAND_EYE_ANDREFF`).
    Andreff,
    /// `andreff-refit`: Andreff's rotation, the translation solved again with it.
    AndreffRefit,
    /// `shah`: Shah 2013, AX=YB (OpenCV's `CALIB_ROBOT_WORLD_HAND_EYE_SHAH`).
    Shah,
    /// `li`: Li et al. 2010, AX=YB (OpenCV's `CALIB_ROBOT_WORLD_HAND_EYE_LI`).
    Li,
    /// `li-refit`: Li's rotations, the translations solved again with them.
    LiRefit,
    /// `ml-refine`: maximum likelihood on the stereo reprojection error.
    MlRefine,
}

impl Method {
    /// All methods, in report order.
    pub const ALL: [Method; 13] = [
        Method::XiePeng,
        Method::XiePengLs,
        Method::TsaiLenz,
        Method::ShiuAhmad,
        Method::ParkMartin,
        Method::HoraudDornaika,
        Method::Daniilidis,
        Method::Andreff,
        Method::AndreffRefit,
        Method::Shah,
        Method::Li,
        Method::LiRefit,
        Method::MlRefine,
    ];

    /// The kebab-case name.
    pub fn name(self) -> &'static str {
        match self {
            Method::XiePeng => "xie-peng",
            Method::XiePengLs => "xie-peng-ls",
            Method::TsaiLenz => "tsai-lenz",
            Method::ShiuAhmad => "shiu-ahmad",
            Method::ParkMartin => "park-martin",
            Method::HoraudDornaika => "horaud-dornaika",
            Method::Daniilidis => "daniilidis",
            Method::Andreff => "andreff",
            Method::AndreffRefit => "andreff-refit",
            Method::Shah => "shah",
            Method::Li => "li",
            Method::LiRefit => "li-refit",
            Method::MlRefine => "ml-refine",
        }
    }

    /// What the method is, in one line.
    pub fn description(self) -> &'static str {
        match self {
            Method::XiePeng => "Xie & Peng 2018, eqs. (9) and (11) as printed: the seed method",
            Method::XiePengLs => {
                "Xie & Peng 2018 corrected: Kabsch rotation, joint linear translation"
            }
            Method::TsaiLenz => "Tsai & Lenz 1989, AX=XB (OpenCV's CALIB_HAND_EYE_TSAI)",
            Method::ShiuAhmad => "Shiu & Ahmad 1989, AX=XB",
            Method::ParkMartin => "Park & Martin 1994, AX=XB (OpenCV's CALIB_HAND_EYE_PARK)",
            Method::HoraudDornaika => {
                "Horaud & Dornaika 1995, AX=XB (OpenCV's CALIB_HAND_EYE_HORAUD)"
            }
            Method::Daniilidis => {
                "Daniilidis 1999, AX=XB by dual quaternions (OpenCV's CALIB_HAND_EYE_DANIILIDIS)"
            }
            Method::Andreff => {
                "Andreff et al. 2001, AX=XB by Kronecker products (OpenCV's CALIB_HAND_EYE_ANDREFF)"
            }
            Method::AndreffRefit => "Andreff's rotation, the translation solved again with it",
            Method::Shah => "Shah 2013, AX=YB (OpenCV's CALIB_ROBOT_WORLD_HAND_EYE_SHAH)",
            Method::Li => "Li et al. 2010, AX=YB (OpenCV's CALIB_ROBOT_WORLD_HAND_EYE_LI)",
            Method::LiRefit => "Li's rotations, the translations solved again with them",
            Method::MlRefine => {
                "maximum likelihood on the stereo reprojection error, robot noise whitened"
            }
        }
    }

    /// Whether the method works on robot and board poses alone (AX=XB, AX=YB), as opposed to
    /// needing the board points themselves (the seed methods, ML refinement).
    pub fn uses_poses_only(self) -> bool {
        !matches!(self, Method::XiePeng | Method::XiePengLs | Method::MlRefine)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A method name that is not in [`Method::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown method '{0}' (expected one of: xie-peng, xie-peng-ls, tsai-lenz, shiu-ahmad, park-martin, horaud-dornaika, daniilidis, andreff, andreff-refit, shah, li, li-refit, ml-refine)"
)]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod(s.to_owned()))
    }
}

/// Settings shared by all methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    /// Which station pairs form motions for the AX=XB methods. Default: [`PairPolicy::All`].
    pub pair_policy: PairPolicy,
    /// A motion rotating by less than this counts as a translation, degrees. Default: 0.5.
    pub min_rotation_deg: f64,
    /// The rotation axes must spread by at least this for AX=XB / AX=YB, degrees. Default: 2.
    pub min_axis_spread_deg: f64,
    /// Settings of the seed methods.
    pub seed: SeedOptions,
    /// Settings of `ml-refine`.
    pub refine: RefineOptions,
    /// The closed form `ml-refine` starts from; `None` takes the first of `xie-peng-ls`,
    /// `tsai-lenz` and `li` that solves the data. Default: `None`.
    pub refine_from: Option<Method>,
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            pair_policy: PairPolicy::All,
            min_rotation_deg: 0.5,
            min_axis_spread_deg: 2.0,
            seed: SeedOptions::default(),
            refine: RefineOptions::default(),
            refine_from: None,
        }
    }
}
