//! A URDF file read into its links and joints, each joint with the line it is on: the
//! elements a kinematic chain needs (`<joint>`'s `type`, `<parent>`, `<child>`, `<origin xyz
//! rpy>`, `<axis xyz>`, `<limit lower upper>`) and the links' names. xacro is not read.

use std::path::Path;

use handeye_solver::Pose;
use nalgebra::{Translation3, UnitQuaternion, Vector3};

use super::UrdfError;

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Turns about its axis within limits.
    Revolute,
    /// Turns about its axis without limits.
    Continuous,
    /// Slides along its axis within limits.
    Prismatic,
    /// Does not move.
    Fixed,
}

/// One `<joint>` as the file gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfJoint {
    /// Its `name`.
    pub name: String,
    /// Its `type`.
    pub kind: JointKind,
    /// `<parent link>`.
    pub parent: String,
    /// `<child link>`.
    pub child: String,
    /// `<origin>`: the joint frame in the parent link's frame at zero motion (`T_parent_joint`).
    pub parent_from_joint: Pose,
    /// `<axis xyz>`, unit, in the joint frame (default x).
    pub axis: Vector3<f64>,
    /// `<limit lower upper>`: radians (revolute) or metres (prismatic); infinite for continuous
    /// and fixed joints.
    pub limits: (f64, f64),
    /// The line of the `<joint>` element, 1-based.
    pub line: u32,
}

/// A URDF file's robot: its name, its links' names and its joints.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfRobot {
    /// `<robot name>`.
    pub name: String,
    /// Every `<link name>`.
    pub links: Vec<String>,
    /// Every `<joint>`, in file order.
    pub joints: Vec<UrdfJoint>,
}

/// Reads the URDF file `file`.
pub fn read(file: &Path) -> Result<UrdfRobot, UrdfError> {
    let text = std::fs::read_to_string(file).map_err(|e| UrdfError::at(file, 0, e.to_string()))?;
    parse(&text, file)
}

/// Parses URDF `text`, naming `file` in errors.
pub fn parse(text: &str, file: &Path) -> Result<UrdfRobot, UrdfError> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| UrdfError::at(file, e.pos().row, format!("not well-formed XML: {e}")))?;
    let line = |node: roxmltree::Node| doc.text_pos_at(node.range().start).row;
    let root = doc.root_element();
    let fail = |node: roxmltree::Node, reason: String| UrdfError::at(file, line(node), reason);
    if root.tag_name().name() != "robot" {
        return Err(fail(
            root,
            format!(
                "<{}>: a URDF's root element is <robot>",
                root.tag_name().name()
            ),
        ));
    }
    // xacro's own output keeps the namespace declaration: its elements and substitutions are
    // what have not been expanded.
    let unexpanded = root.descendants().find(|n| {
        n.tag_name()
            .namespace()
            .is_some_and(|ns| ns.contains("xacro"))
            || n.attributes()
                .any(|a| a.value().contains("${") || a.value().contains("$("))
    });
    if let Some(node) = unexpanded {
        return Err(fail(
            node,
            "this is a xacro file, which handeye does not expand: run `xacro FILE.urdf.xacro > \
             FILE.urdf` (ROS's xacro package) and give the URDF"
                .into(),
        ));
    }
    let mut links = Vec::new();
    let mut joints = Vec::new();
    for node in root.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => {
                let name = node
                    .attribute("name")
                    .ok_or_else(|| fail(node, "<link> without a name".into()))?;
                if links.iter().any(|l| l == name) {
                    return Err(fail(node, format!("link {name:?} is declared twice")));
                }
                links.push(name.to_owned());
            }
            "joint" => joints.push(joint(node, line(node), &fail)?),
            _ => {}
        }
    }
    Ok(UrdfRobot {
        name: root.attribute("name").unwrap_or("robot").to_owned(),
        links,
        joints,
    })
}

/// Three numbers separated by spaces, from attribute `what` of `node`.
fn triple<'a>(
    node: roxmltree::Node<'a, 'a>,
    what: &str,
    default: [f64; 3],
    fail: &dyn Fn(roxmltree::Node, String) -> UrdfError,
) -> Result<[f64; 3], UrdfError> {
    let Some(text) = node.attribute(what) else {
        return Ok(default);
    };
    let values: Vec<f64> = text
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|_| fail(node, format!("{what}=\"{text}\": expected three numbers")))?;
    match values.as_slice() {
        [a, b, c] if values.iter().all(|v| v.is_finite()) => Ok([*a, *b, *c]),
        _ => Err(fail(
            node,
            format!("{what}=\"{text}\": expected three finite numbers"),
        )),
    }
}

/// The `<joint>` element `node`, on line `line`.
fn joint(
    node: roxmltree::Node,
    line: u32,
    fail: &dyn Fn(roxmltree::Node, String) -> UrdfError,
) -> Result<UrdfJoint, UrdfError> {
    let name = node
        .attribute("name")
        .ok_or_else(|| fail(node, "<joint> without a name".into()))?
        .to_owned();
    let kind = match node.attribute("type") {
        Some("revolute") => JointKind::Revolute,
        Some("continuous") => JointKind::Continuous,
        Some("prismatic") => JointKind::Prismatic,
        Some("fixed") => JointKind::Fixed,
        Some(other @ ("floating" | "planar")) => {
            return Err(fail(
                node,
                format!(
                    "joint {name:?} is {other}: an arm's chain has revolute, continuous, prismatic and fixed joints"
                ),
            ));
        }
        Some(other) => {
            return Err(fail(
                node,
                format!(
                    "joint {name:?} has the unknown type {other:?}: expected revolute, continuous, \
                     prismatic or fixed"
                ),
            ));
        }
        None => return Err(fail(node, format!("joint {name:?} has no type"))),
    };
    let child_named = |tag: &str| -> Result<String, UrdfError> {
        node.children()
            .find(|c| c.has_tag_name(tag))
            .and_then(|c| c.attribute("link"))
            .map(str::to_owned)
            .ok_or_else(|| fail(node, format!("joint {name:?} has no <{tag} link=\"...\"/>")))
    };
    let parent = child_named("parent")?;
    let child = child_named("child")?;
    let parent_from_joint = match node.children().find(|c| c.has_tag_name("origin")) {
        None => Pose::identity(),
        Some(origin) => {
            let [x, y, z] = triple(origin, "xyz", [0.0; 3], fail)?;
            let [roll, pitch, yaw] = triple(origin, "rpy", [0.0; 3], fail)?;
            // URDF's rpy: fixed axes x, y, z, so R = Rz(yaw) Ry(pitch) Rx(roll).
            Pose::from_parts(
                Translation3::new(x, y, z),
                UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            )
        }
    };
    // A fixed joint's axis means nothing (xacro's output writes "0 0 0" there).
    let axis = match node.children().find(|c| c.has_tag_name("axis")) {
        None => Vector3::x(),
        Some(_) if kind == JointKind::Fixed => Vector3::x(),
        Some(a) => {
            let v = Vector3::from(triple(a, "xyz", [1.0, 0.0, 0.0], fail)?);
            if v.norm() < 1e-12 {
                return Err(fail(a, format!("joint {name:?}: the axis is zero")));
            }
            v.normalize()
        }
    };
    let limits = match kind {
        JointKind::Continuous | JointKind::Fixed => (f64::NEG_INFINITY, f64::INFINITY),
        JointKind::Revolute | JointKind::Prismatic => {
            let limit = node
                .children()
                .find(|c| c.has_tag_name("limit"))
                .ok_or_else(|| {
                    fail(
                        node,
                        format!("joint {name:?} is {kind:?} without a <limit>").to_lowercase(),
                    )
                })?;
            let bound = |what: &str| -> Result<f64, UrdfError> {
                match limit.attribute(what) {
                    None => Ok(0.0),
                    Some(t) => t
                        .trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            fail(
                                limit,
                                format!("joint {name:?}: {what}=\"{t}\" is not a number"),
                            )
                        }),
                }
            };
            let (lower, upper) = (bound("lower")?, bound("upper")?);
            if lower > upper {
                return Err(fail(
                    limit,
                    format!("joint {name:?}: lower limit {lower} above upper {upper}"),
                ));
            }
            (lower, upper)
        }
    };
    Ok(UrdfJoint {
        name,
        kind,
        parent,
        child,
        parent_from_joint,
        axis,
        limits,
        line,
    })
}
