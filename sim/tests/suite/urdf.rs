//! URDF arms: a DH preset written as URDF moves as the DH arm does, a 7-joint arm's inverse
//! kinematics, and malformed files named by file and line. (Against pinocchio, on the URDFs
//! pybullet ships: the Python package's tests.)

use std::fmt::Write as _;
use std::path::Path;

use handeye_sim::arm::urdf::{ChainIkOptions, JointKind, UrdfChain, parse};
use handeye_sim::arm::{Arm, DhConvention, Joints, presets};
use handeye_solver::Pose;
use nalgebra::{DVector, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// URDF's `xyz` and `rpy` of a pose.
fn origin(pose: &Pose) -> String {
    let t = pose.translation.vector;
    let (r, p, y) = pose.rotation.euler_angles();
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{r} {p} {y}\"/>",
        t.x, t.y, t.z
    )
}

/// A standard-DH arm as URDF: joint i's origin is link i-1's fixed part `Tz(d) Tx(a) Rx(alpha)`
/// with joint i's angle offset turned in, its axis z; the flange a fixed joint after the last.
fn as_urdf(arm: &Arm) -> String {
    assert_eq!(arm.convention, DhConvention::Standard);
    let mut out = format!("<robot name=\"{}\">\n", arm.name);
    for k in 0..=7 {
        let _ = writeln!(out, "  <link name=\"l{k}\"/>");
    }
    let mut before = Pose::identity();
    for (i, l) in arm.links.iter().enumerate() {
        let offset = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), l.theta_offset_rad);
        let joint_origin = before * Pose::from_parts(Default::default(), offset);
        let _ = writeln!(
            out,
            "  <joint name=\"j{}\" type=\"revolute\">\n    <parent link=\"l{i}\"/>\n    <child \
             link=\"l{}\"/>\n    {}\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"{}\" \
             upper=\"{}\" effort=\"1\" velocity=\"1\"/>\n  </joint>",
            i + 1,
            i + 1,
            origin(&joint_origin),
            l.min_rad,
            l.max_rad
        );
        before = Pose::from_parts(
            nalgebra::Translation3::new(l.a_m, 0.0, l.d_m),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), l.alpha_rad),
        );
    }
    let _ = writeln!(
        out,
        "  <joint name=\"flange\" type=\"fixed\">\n    <parent link=\"l6\"/>\n    <child \
         link=\"l7\"/>\n    {}\n  </joint>\n</robot>",
        origin(&(before * arm.last_from_flange))
    );
    out
}

fn chain_of(text: &str, base: &str, tip: &str) -> UrdfChain {
    let file = Path::new("test.urdf");
    UrdfChain::new(&parse::parse(text, file).expect("parses"), base, tip, file).expect("a chain")
}

#[test]
fn a_dh_preset_written_as_urdf_moves_as_the_dh_arm() {
    let mut rng = ChaCha8Rng::seed_from_u64(46);
    for arm in [presets::ur5e(), presets::puma560()] {
        let chain = chain_of(&as_urdf(&arm), "l0", "l7");
        assert_eq!(chain.dof(), 6);
        assert!(chain.joints.iter().all(|j| j.kind == JointKind::Revolute));
        let mut worst = 0.0_f64;
        for _ in 0..200 {
            let q: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
            let dh = arm.forward(&Joints::from_column_slice(&q));
            let urdf = chain.forward(&DVector::from_vec(q.clone()));
            worst = worst.max((dh.to_homogeneous() - urdf.to_homogeneous()).abs().max());
            // The Jacobians agree as well (rows: angular, linear velocity of the flange).
            let gap = arm.jacobian(&Joints::from_column_slice(&q))
                - chain
                    .jacobian(&DVector::from_vec(q))
                    .fixed_view::<6, 6>(0, 0);
            worst = worst.max(gap.abs().max());
        }
        assert!(worst < 1e-12, "{}: {worst:e}", arm.name);
    }
}

/// A 7-joint arm in the iiwa's layout (alternating z and y axes, 0.34/0.4/0.4/0.126 m).
const SEVEN: &str = r#"<robot name="seven">
  <link name="base"/><link name="a1"/><link name="a2"/><link name="a3"/><link name="a4"/>
  <link name="a5"/><link name="a6"/><link name="a7"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a1"/>
    <origin xyz="0 0 0.1575"/><axis xyz="0 0 1"/><limit lower="-2.96" upper="2.96"/></joint>
  <joint name="j2" type="revolute"><parent link="a1"/><child link="a2"/>
    <origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/><axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.09"/></joint>
  <joint name="j3" type="revolute"><parent link="a2"/><child link="a3"/>
    <origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/><axis xyz="0 0 1"/>
    <limit lower="-2.96" upper="2.96"/></joint>
  <joint name="j4" type="revolute"><parent link="a3"/><child link="a4"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.09"/></joint>
  <joint name="j5" type="revolute"><parent link="a4"/><child link="a5"/>
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.96" upper="2.96"/></joint>
  <joint name="j6" type="revolute"><parent link="a5"/><child link="a6"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.09"/></joint>
  <joint name="j7" type="revolute"><parent link="a6"/><child link="a7"/>
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05"/></joint>
  <joint name="flange" type="fixed"><parent link="a7"/><child link="tool"/>
    <origin xyz="0 0 0.045"/></joint>
</robot>"#;

#[test]
fn a_seven_joint_arm_reaches_random_poses_within_its_limits() {
    let chain = chain_of(SEVEN, "base", "tool");
    assert_eq!(chain.dof(), 7);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let options = ChainIkOptions::default();
    let mut reached = 0;
    for _ in 0..50 {
        let q: DVector<f64> = DVector::from_iterator(
            7,
            chain
                .joints
                .iter()
                .map(|j| rng.random_range(0.7 * j.limits.0..0.7 * j.limits.1)),
        );
        let target = chain.forward(&q);
        let start = &q + DVector::from_iterator(7, (0..7).map(|_| rng.random_range(-0.2..0.2)));
        let Some(found) = chain.inverse(&target, &start, &options) else {
            continue;
        };
        reached += 1;
        let gap = chain.forward(&found).inverse() * target;
        assert!(gap.translation.vector.norm() < 1e-10 && gap.rotation.angle() < 1e-10);
        assert!(
            found
                .iter()
                .zip(&chain.joints)
                .all(|(v, j)| (j.limits.0..=j.limits.1).contains(v))
        );
    }
    assert!(reached >= 45, "{reached} of 50 reached");
}

fn error_of(text: &str, base: &str, tip: &str) -> String {
    let file = Path::new("arm.urdf");
    parse::parse(text, file)
        .and_then(|robot| UrdfChain::new(&robot, base, tip, file))
        .expect_err("refused")
        .to_string()
}

#[test]
fn a_malformed_urdf_is_named_by_file_line_and_element() {
    let two = |joint: &str| {
        format!("<robot name=\"r\">\n  <link name=\"a\"/>\n  <link name=\"b\"/>\n{joint}\n</robot>")
    };
    let unknown = two(
        "  <joint name=\"j\" type=\"screw\">\n    <parent link=\"a\"/><child link=\"b\"/>\n  </joint>",
    );
    let text = error_of(&unknown, "a", "b");
    assert!(
        text.starts_with("arm.urdf:4: joint \"j\" has the unknown type \"screw\""),
        "{text}"
    );
    let missing = two(
        "  <joint name=\"j\" type=\"fixed\">\n    <parent link=\"a\"/><child link=\"c\"/>\n  </joint>",
    );
    let text = error_of(&missing, "a", "b");
    assert!(
        text.contains("arm.urdf:4: joint \"j\" names the link \"c\", which is not declared"),
        "{text}"
    );
    let looped = two(
        "  <joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint>\n  \
         <joint name=\"k\" type=\"continuous\"><parent link=\"b\"/><child link=\"a\"/></joint>",
    );
    let text = error_of(&looped, "a", "b");
    assert!(text.contains("loop"), "{text}");
    let two_parents = "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>\n\
         <joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"c\"/></joint>\n\
         <joint name=\"k\" type=\"continuous\"><parent link=\"b\"/><child link=\"c\"/></joint></robot>";
    let text = error_of(two_parents, "a", "c");
    assert!(
        text.contains("arm.urdf:3: link \"c\" is the child of two joints"),
        "{text}"
    );
    let text = error_of(
        "<robot name=\"r\">\n  <link name=\"a\">\n</robot>",
        "a",
        "b",
    );
    assert!(
        text.starts_with("arm.urdf:3: not well-formed XML"),
        "{text}"
    );
    let no_limit = two(
        "  <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>",
    );
    let text = error_of(&no_limit, "a", "b");
    assert!(text.contains("revolute without a <limit>"), "{text}");
    let xacro = "<robot name=\"r\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n  \
                 <xacro:property name=\"l\" value=\"1\"/>\n</robot>";
    let text = error_of(xacro, "a", "b");
    assert!(
        text.starts_with("arm.urdf:2: this is a xacro file"),
        "{text}"
    );
    assert!(text.contains("xacro FILE.urdf.xacro > FILE.urdf"), "{text}");
    let substituted = two(
        "  <joint name=\"j\" type=\"fixed\"><origin xyz=\"${l} 0 0\"/>\n    <parent \
         link=\"a\"/><child link=\"b\"/></joint>",
    );
    assert!(error_of(&substituted, "a", "b").contains("this is a xacro file"));
    // xacro's own output keeps the namespace declaration; it is read.
    let expanded = "<robot name=\"r\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n  \
                    <link name=\"a\"/><link name=\"b\"/>\n  <joint name=\"j\" \
                    type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>";
    assert_eq!(chain_of(expanded, "a", "b").dof(), 1);
}
