//! Collision checks of a station: the arm's links (capsules between consecutive joint frames)
//! and what the flange carries (a box: the board eye-to-hand, the stereo rig eye-in-hand)
//! against the table, the camera and its stand or the board and its stand, other obstacles and
//! each other, with parry's exact intersection tests (as rapier uses them).

use handeye_solver::Pose;
use nalgebra::Vector3;
use rapier3d::parry::query::intersection_test;
use rapier3d::parry::shape::{Capsule, Cuboid, Shape};

use super::bridge;
use crate::arm::{Arm, Joints};

/// The board's name as a body (eye-to-hand on the flange, eye-in-hand in the cell).
pub const BOARD: &str = "board";

/// The names of the bodies a workcell makes itself; another obstacle may not take one.
pub const BUILT_IN_BODIES: [&str; 5] = ["table", "camera", "camera stand", BOARD, "board stand"];

/// A box-shaped obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Its name in messages (`"table"`, `"camera stand"`).
    pub name: String,
    /// Pose of the box centre in the base frame.
    pub base_from_box: Pose,
    /// Half extents along the box axes, metres.
    pub half_extents_m: Vector3<f64>,
}

/// A box the flange carries.
#[derive(Debug, Clone, PartialEq)]
pub struct Carried {
    /// Its name in messages (`"board"`, `"camera"`).
    pub name: String,
    /// Pose of the box centre in the flange frame.
    pub flange_from_box: Pose,
    /// Half extents along the box axes, metres.
    pub half_extents_m: Vector3<f64>,
}

impl Carried {
    /// The stereo rig's body with its left camera at `flange_from_cam` and the right one
    /// `baseline_m` along the camera's x: a box 6 cm wider than the baseline, 8 cm high and 8
    /// cm deep, reaching back from the lenses (the camera's z = 0 plane).
    pub fn stereo_rig(flange_from_cam: &Pose, baseline_m: f64) -> Self {
        let depth = 0.04;
        Self {
            name: BUILT_IN_BODIES[1].into(),
            flange_from_box: flange_from_cam * Pose::translation(0.5 * baseline_m, 0.0, -depth),
            half_extents_m: Vector3::new(0.5 * baseline_m + 0.03, 0.04, depth),
        }
    }
}

/// The robot's surroundings and its collision geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Workcell {
    /// Fixed obstacles: the table, the camera and its stand or the board and its stand,
    /// anything else.
    pub obstacles: Vec<Obstacle>,
    /// Radius of every link capsule, metres. Default: 0.04.
    pub link_radius_m: f64,
    /// What the flange carries: the board eye-to-hand, the rig eye-in-hand.
    pub carried: Carried,
}

/// The table: its top the plane z = `top_z_m` of the base frame, 2 x 2 m, 10 cm thick.
fn table(top_z_m: f64) -> Obstacle {
    Obstacle {
        name: BUILT_IN_BODIES[0].into(),
        base_from_box: Pose::translation(0.0, 0.0, top_z_m - 0.05),
        half_extents_m: Vector3::new(1.0, 1.0, 0.05),
    }
}

/// A 6 cm square post from the table top `top_z_m` up to `top`, under the point `(x, y)`.
fn post(name: &str, top_z_m: f64, (x, y): (f64, f64), top: f64) -> Obstacle {
    let height = (top - top_z_m).max(0.0);
    Obstacle {
        name: name.into(),
        base_from_box: Pose::translation(x, y, top_z_m + 0.5 * height),
        half_extents_m: Vector3::new(0.03, 0.03, 0.5 * height),
    }
}

impl Workcell {
    /// A table whose top is the plane z = `top_z_m` of the base frame (the robot stands on it;
    /// 2 x 2 m, 10 cm thick), a camera stand as a 12 cm box around the camera and its mount
    /// reaching down to the table, and the board of the given size on the flange.
    pub fn standard(
        top_z_m: f64,
        base_from_cam: &Pose,
        flange_from_board: Pose,
        board_half_extents_m: Vector3<f64>,
    ) -> Self {
        let cam = base_from_cam.translation.vector;
        // The stand: a post from the table to 10 cm below the camera, 20 cm behind it along
        // its optical axis, and a box around the camera head.
        let behind: Vector3<f64> = base_from_cam.rotation * Vector3::new(0.0, 0.0, -0.2);
        Self {
            obstacles: vec![
                table(top_z_m),
                Obstacle {
                    name: BUILT_IN_BODIES[1].into(),
                    base_from_box: *base_from_cam,
                    half_extents_m: Vector3::new(0.12, 0.06, 0.06),
                },
                post(
                    BUILT_IN_BODIES[2],
                    top_z_m,
                    (cam.x + behind.x, cam.y + behind.y),
                    cam.z - 0.1,
                ),
            ],
            link_radius_m: 0.04,
            carried: Carried {
                name: BOARD.into(),
                flange_from_box: flange_from_board,
                half_extents_m: board_half_extents_m,
            },
        }
    }

    /// The eye-in-hand cell: the table as in [`Workcell::standard`], the board of the given
    /// half extents (its centre at `base_from_board`, z its half thickness) on a post from the
    /// table to just under its centre, and `rig` on the flange.
    pub fn eye_in_hand(
        top_z_m: f64,
        rig: Carried,
        base_from_board: &Pose,
        board_half_extents_m: Vector3<f64>,
    ) -> Self {
        let centre = base_from_board.translation.vector;
        Self {
            obstacles: vec![
                table(top_z_m),
                Obstacle {
                    name: BOARD.into(),
                    base_from_box: *base_from_board,
                    half_extents_m: board_half_extents_m,
                },
                post(
                    BUILT_IN_BODIES[4],
                    top_z_m,
                    (centre.x, centre.y),
                    centre.z - 2.0 * board_half_extents_m.z,
                ),
            ],
            link_radius_m: 0.04,
            carried: rig,
        }
    }

    /// The lowest point of the obstacle named `name` in the base frame (z, metres), where there
    /// is one.
    pub fn lowest_z_of(&self, name: &str) -> Option<f64> {
        let o = self.obstacles.iter().find(|o| o.name == name)?;
        let r = o.base_from_box.rotation.to_rotation_matrix();
        let reach: f64 = (0..3)
            .map(|k| r.matrix()[(2, k)].abs() * o.half_extents_m[k])
            .sum();
        Some(o.base_from_box.translation.vector.z - reach)
    }
}

/// Two bodies of a station touch.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{first} collides with {second}")]
pub struct Collision {
    /// One body (`"link 3"`, `"board"`).
    pub first: String,
    /// The other.
    pub second: String,
}

struct Body {
    name: String,
    pose: Pose,
    shape: Box<dyn Shape>,
    /// Index in the chain (links 0-5, what the flange carries 6) for self-collision filtering;
    /// obstacles none.
    chain: Option<usize>,
}

impl Workcell {
    fn bodies(&self, arm: &Arm, q: &Joints) -> Vec<Body> {
        let frames = arm.frames(q);
        let mut bodies = Vec::new();
        for k in 0..6 {
            let a = frames[k].translation.vector;
            let b = frames[k + 1].translation.vector;
            if (b - a).norm() < 1e-3 {
                continue;
            }
            bodies.push(Body {
                name: format!("link {}", k + 1),
                pose: Pose::identity(),
                shape: Box::new(Capsule::new(
                    bridge::vector(&a),
                    bridge::vector(&b),
                    self.link_radius_m as rapier3d::math::Real,
                )),
                chain: Some(k),
            });
        }
        bodies.push(Body {
            name: self.carried.name.clone(),
            pose: frames[6] * self.carried.flange_from_box,
            shape: Box::new(Cuboid::new(bridge::vector(&self.carried.half_extents_m))),
            chain: Some(6),
        });
        for o in &self.obstacles {
            bodies.push(Body {
                name: o.name.clone(),
                pose: o.base_from_box,
                shape: Box::new(Cuboid::new(bridge::vector(&o.half_extents_m))),
                chain: None,
            });
        }
        bodies
    }

    /// Fails with the first pair of bodies that intersect at joints `q`. Links closer than three
    /// places in the chain are not tested against each other (they meet at their joints), nor
    /// what the flange carries against the last two links; link 1 stands on the table.
    pub fn check(&self, arm: &Arm, q: &Joints) -> Result<(), Collision> {
        let bodies = self.bodies(arm, q);
        for (i, a) in bodies.iter().enumerate() {
            for b in &bodies[i + 1..] {
                let skip = match (a.chain, b.chain) {
                    (Some(x), Some(y)) => y.abs_diff(x) < 3,
                    (Some(0), None) | (None, Some(0)) => a.name == "table" || b.name == "table",
                    (None, None) => true,
                    _ => false,
                };
                if skip {
                    continue;
                }
                let hit = intersection_test(
                    &bridge::pose(&a.pose),
                    a.shape.as_ref(),
                    &bridge::pose(&b.pose),
                    b.shape.as_ref(),
                )
                // A pair parry cannot test counts as touching: never pass a station unchecked.
                .map_or(true, |r| r.intersecting);
                if hit {
                    return Err(Collision {
                        first: a.name.clone(),
                        second: b.name.clone(),
                    });
                }
            }
        }
        Ok(())
    }
}

impl crate::arm::protocol::StationCheck for Workcell {
    fn check(&self, arm: &Arm, q: &Joints) -> Result<(), String> {
        Workcell::check(self, arm, q).map_err(|c| c.to_string())
    }
}
