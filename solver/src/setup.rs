//! Where the camera is: beside the robot (eye-to-hand) or on its flange (eye-in-hand).

use std::fmt;
use std::str::FromStr;

/// A hand-eye set-up, named as on the command line and in files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum SetUp {
    /// `eye-to-hand`: the camera stands in the cell (`base_from_cam`), the board is on the
    /// flange (`flange_from_target`).
    #[default]
    EyeToHand,
    /// `eye-in-hand`: the camera is on the flange (`flange_from_cam`), the board stands in the
    /// cell (`base_from_target`).
    EyeInHand,
}

impl SetUp {
    /// Both set-ups.
    pub const ALL: [SetUp; 2] = [SetUp::EyeToHand, SetUp::EyeInHand];

    /// The kebab-case name.
    pub fn name(self) -> &'static str {
        match self {
            SetUp::EyeToHand => "eye-to-hand",
            SetUp::EyeInHand => "eye-in-hand",
        }
    }

    /// Its name as KinHEC's `configuration` key writes it (`eye_to_hand`, `eye_in_hand`): what
    /// truth files carry, so that a truth read as the other set-up is refused.
    pub fn configuration(self) -> &'static str {
        match self {
            SetUp::EyeToHand => "eye_to_hand",
            SetUp::EyeInHand => "eye_in_hand",
        }
    }

    /// The two unknowns' names, camera first (`base_from_cam`, `flange_from_target` or
    /// `flange_from_cam`, `base_from_target`).
    pub fn unknowns(self) -> [&'static str; 2] {
        match self {
            SetUp::EyeToHand => ["base_from_cam", "flange_from_target"],
            SetUp::EyeInHand => ["flange_from_cam", "base_from_target"],
        }
    }

    /// The same as files write them (`T_base_cam`, `T_ee_target` or `T_ee_cam`,
    /// `T_base_target`).
    pub fn unknown_matrices(self) -> [&'static str; 2] {
        match self {
            SetUp::EyeToHand => ["T_base_cam", "T_ee_target"],
            SetUp::EyeInHand => ["T_ee_cam", "T_base_target"],
        }
    }

    /// The prefixes of the unknowns' error names (`base_cam`, `flange_target` or `flange_cam`,
    /// `base_target`: `base_cam_rot_deg`, ...).
    pub fn error_prefixes(self) -> [&'static str; 2] {
        match self {
            SetUp::EyeToHand => ["base_cam", "flange_target"],
            SetUp::EyeInHand => ["flange_cam", "base_target"],
        }
    }

    /// `name`, an error name of the eye-to-hand unknowns (`base_cam_rot_deg`), as this set-up
    /// spells it (`flange_cam_rot_deg`); other names as they are.
    pub fn error_name(self, name: &str) -> String {
        let [camera, other] = SetUp::EyeToHand.error_prefixes();
        let [to_camera, to_other] = self.error_prefixes();
        if let Some(rest) = name.strip_prefix(camera) {
            format!("{to_camera}{rest}")
        } else if let Some(rest) = name.strip_prefix(other) {
            format!("{to_other}{rest}")
        } else {
            name.to_owned()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names parse back, and error names follow the set-up's unknowns.
    #[test]
    fn names_round_trip_and_error_names_follow_the_unknowns() {
        for set_up in SetUp::ALL {
            assert_eq!(set_up.name().parse::<SetUp>(), Ok(set_up));
        }
        assert!("eye-on-hand".parse::<SetUp>().is_err());
        let eih = SetUp::EyeInHand;
        assert_eq!(eih.error_name("base_cam_rot_deg"), "flange_cam_rot_deg");
        assert_eq!(
            eih.error_name("flange_target_trans_mm"),
            "base_target_trans_mm"
        );
        assert_eq!(eih.error_name("positioning_mm"), "positioning_mm");
        assert_eq!(
            SetUp::EyeToHand.error_name("base_cam_rot_deg"),
            "base_cam_rot_deg"
        );
    }
}

impl fmt::Display for SetUp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set-up name that is neither `eye-to-hand` nor `eye-in-hand`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown set-up '{0}' (expected eye-to-hand or eye-in-hand)")]
pub struct UnknownSetUp(pub String);

impl FromStr for SetUp {
    type Err = UnknownSetUp;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SetUp::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownSetUp(s.to_owned()))
    }
}
