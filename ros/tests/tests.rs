//! The bag reader and writer on each other's files, the frames chained, and bad bags.

use std::path::{Path, PathBuf};

use handeye_ros::{
    BagError, Recorded, SessionFrames, Stamp, Storage, TfTree, Transform, read_transforms, session,
    write_transforms,
};
use handeye_solver::Pose;
use nalgebra::{Translation3, UnitQuaternion, Vector3};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("handeye-ros-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

fn pose(k: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(0.3 + 0.01 * k, -0.2 + 0.02 * k.sin(), 0.5),
        UnitQuaternion::from_euler_angles(0.1 * k.cos(), 0.2 * k.sin(), 0.05 * k),
    )
}

fn stamp(ns: i64) -> Stamp {
    Stamp::from_nanoseconds(ns).expect("a stamp")
}

/// A session: the robot's chain base_link -> link1 (dynamic) -> tool0 (static), the camera's
/// camera_link -> camera_optical (static) -> board (dynamic), at 1.7e9 s.
fn recording() -> Vec<(Transform, bool)> {
    let t0 = 1_700_000_000_000_000_000i64;
    let mut out = vec![
        (
            Transform::from_pose(stamp(t0), "link1", "tool0", &pose(-1.0)),
            true,
        ),
        (
            Transform::from_pose(stamp(t0), "camera_link", "camera_optical", &pose(-2.0)),
            true,
        ),
    ];
    for k in 0..12 {
        let t = t0 + k * 100_000_000;
        out.push((
            Transform::from_pose(stamp(t), "base_link", "link1", &pose(k as f64)),
            false,
        ));
        if k % 3 == 1 {
            out.push((
                Transform::from_pose(
                    stamp(t + 50_000_000),
                    "camera_optical",
                    "board",
                    &pose(0.5 * k as f64),
                ),
                false,
            ));
        }
    }
    out
}

fn frames() -> SessionFrames {
    SessionFrames {
        base: "base_link".into(),
        tool: "tool0".into(),
        camera: "camera_link".into(),
        target: "board".into(),
    }
}

#[test]
fn each_storage_reads_back_what_was_written_bit_for_bit() {
    let dir = scratch("round-trip");
    let written = recording();
    for storage in [Storage::Sqlite3, Storage::Mcap] {
        let bag = dir.join(storage.identifier());
        write_transforms(&bag, storage, &written).expect("writes");
        assert!(bag.join("metadata.yaml").is_file());
        let read = read_transforms(&bag).expect("reads");
        let mut expected = written.clone();
        // The bag holds them in bag-time order, statics at the earliest stamp.
        expected.sort_by_key(|(t, _)| t.stamp);
        let got: Vec<(Transform, bool)> = read
            .into_iter()
            .map(|r| (r.transform, r.is_static))
            .collect();
        assert_eq!(got.len(), expected.len(), "{storage:?}");
        for (g, e) in got.iter().zip(&expected) {
            assert_eq!(g.0.stamp, e.0.stamp);
            assert_eq!(g.0.parent, e.0.parent);
            assert_eq!(g.0.child, e.0.child);
            assert_eq!(g.1, e.1);
            for (a, b) in
                g.0.translation
                    .iter()
                    .chain(&g.0.rotation_xyzw)
                    .zip(e.0.translation.iter().chain(&e.0.rotation_xyzw))
            {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
        // A storage file alone reads as its folder does.
        let file = bag.join(format!(
            "{}_0.{}",
            storage.identifier(),
            match storage {
                Storage::Sqlite3 => "db3",
                Storage::Mcap => "mcap",
            }
        ));
        assert_eq!(read_transforms(&file).expect("reads").len(), expected.len());
        // A second write into the same folder is refused and changes nothing.
        let error = write_transforms(&bag, storage, &written).expect_err("exists");
        assert!(error.to_string().contains("already exists"), "{error}");
    }
}

fn recorded() -> Vec<Recorded> {
    recording()
        .into_iter()
        .map(|(transform, is_static)| Recorded {
            bag_time_ns: transform.stamp.nanoseconds(),
            transform,
            is_static,
        })
        .collect()
}

#[test]
fn chains_compose_the_edges_at_each_stamp() {
    let s = session(&recorded(), &frames()).expect("a session");
    assert_eq!(s.robot.poses().len(), 12);
    assert_eq!(s.camera.poses().len(), 4);
    assert_eq!(s.epoch_ns, 1_700_000_000_000_000_000);
    // T_base_tool = T_base_link1 T_link1_tool0; exact at the link's own stamps.
    for (k, p) in s.robot.poses().iter().enumerate() {
        let expected = pose(k as f64) * pose(-1.0);
        assert!((p.to_homogeneous() - expected.to_homogeneous()).abs().max() < 1e-15);
        assert!((s.robot.times_s()[k] - 0.1 * k as f64).abs() < 1e-12);
    }
    // The camera's chain starts at camera_link: T_camlink_optical T_optical_board.
    let expected = pose(-2.0) * pose(0.5);
    assert!(
        (s.camera.poses()[0].to_homogeneous() - expected.to_homogeneous())
            .abs()
            .max()
            < 1e-15
    );
    assert!((s.camera.times_s()[0] - 0.15).abs() < 1e-12);
    // Looked up the other way, a chain is the inverse.
    let tree = TfTree::new(&recorded()).expect("a tree");
    let back = tree.samples("board", "camera_link").expect("a chain");
    let gap =
        (back.poses[0] * s.camera.poses()[0]).to_homogeneous() - nalgebra::Matrix4::identity();
    assert!(gap.abs().max() < 1e-14);
}

#[test]
fn a_chain_between_stamps_is_interpolated_and_never_extrapolated() {
    // Two dynamic edges on different stamps: the sparser one drives, the other interpolated.
    let edge = |ns: i64, parent: &str, child: &str, x: f64| Recorded {
        transform: Transform::from_pose(
            stamp(ns),
            parent,
            child,
            &Pose::from_parts(Translation3::new(x, 0.0, 0.0), UnitQuaternion::identity()),
        ),
        is_static: false,
        bag_time_ns: ns,
    };
    let recorded = vec![
        edge(0, "a", "b", 0.0),
        edge(10, "a", "b", 1.0),
        edge(20, "a", "b", 2.0),
        edge(5, "b", "c", 10.0),
        edge(25, "b", "c", 30.0),
    ];
    let tree = TfTree::new(&recorded).expect("a tree");
    let chain = tree.samples("a", "c").expect("a chain");
    // Stamp 5: a-b at 0.5, b-c at 10; stamp 25 is past a-b's last sample: left out.
    assert_eq!(chain.stamps_ns, vec![5]);
    assert_eq!(chain.left_out, 1);
    assert_eq!(
        chain.poses[0].translation.vector,
        Vector3::new(10.5, 0.0, 0.0)
    );
}

#[test]
fn a_frame_missing_from_the_bag_is_named_with_the_frames_there() {
    let mut f = frames();
    f.tool = "tool_0".into();
    let error = session(&recorded(), &f).expect_err("no such frame");
    let text = error.to_string();
    assert!(
        text.contains("robot chain (base_link -> tool_0)")
            && text.contains("frame \"tool_0\" is in no transform")
            && text.contains("tool0"),
        "{text}"
    );
    // Frames in two trees, and a chain that never moves.
    f = frames();
    f.target = "link1".into();
    let text = session(&recorded(), &f).expect_err("apart").to_string();
    assert!(text.contains("separate trees"), "{text}");
    f = frames();
    f.base = "link1".into();
    let text = session(&recorded(), &f).expect_err("static").to_string();
    assert!(text.contains("is static"), "{text}");
}

#[test]
fn a_loop_or_a_frame_with_two_parents_is_not_a_tree() {
    let edge = |parent: &str, child: &str| Recorded {
        transform: Transform::from_pose(stamp(0), parent, child, &Pose::identity()),
        is_static: true,
        bag_time_ns: 0,
    };
    let error = TfTree::new(&[edge("a", "b"), edge("b", "c"), edge("c", "a")]).expect_err("loop");
    assert!(error.to_string().contains("loop"), "{error}");
    let error = TfTree::new(&[edge("a", "b"), edge("c", "b")]).expect_err("two parents");
    assert!(error.to_string().contains("two parents"), "{error}");
    let mut bad = edge("a", "b");
    bad.transform.rotation_xyzw = [0.0, 0.0, 0.0, 2.0];
    let error = TfTree::new(&[bad]).expect_err("not unit");
    assert!(error.to_string().contains("norm 2"), "{error}");
}

fn cut(file: &Path, keep: f64) {
    let bytes = std::fs::read(file).expect("reads");
    std::fs::write(file, &bytes[..(bytes.len() as f64 * keep) as usize]).expect("writes");
}

#[test]
fn a_truncated_storage_file_names_the_file() {
    let dir = scratch("truncated");
    for (storage, file) in [
        (Storage::Mcap, "mcap_0.mcap"),
        (Storage::Sqlite3, "sqlite3_0.db3"),
    ] {
        let bag = dir.join(storage.identifier());
        write_transforms(&bag, storage, &recording()).expect("writes");
        cut(&bag.join(file), 0.6);
        let error = read_transforms(&bag).expect_err("truncated");
        assert!(matches!(error, BagError::Storage { .. }), "{error:?}");
        assert!(error.to_string().contains(file), "{error}");
    }
    // MCAP says where it stopped.
    let error = read_transforms(&dir.join("mcap")).expect_err("truncated");
    assert!(
        error.to_string().contains("bytes (is the file cut short?)"),
        "{error}"
    );
}

#[test]
fn a_bag_without_metadata_or_of_another_storage_is_refused() {
    let dir = scratch("metadata");
    let error = read_transforms(&dir).expect_err("no metadata");
    assert!(error.to_string().contains("metadata.yaml"), "{error}");
    std::fs::write(
        dir.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: leveldb\n  \
         relative_file_paths: [a.ldb]\n",
    )
    .expect("writes");
    let error = read_transforms(&dir).expect_err("another storage");
    assert!(
        error
            .to_string()
            .contains("\"leveldb\": expected sqlite3 or mcap"),
        "{error}"
    );
    let error = read_transforms(&dir.join("nothing.txt")).expect_err("no file");
    assert!(error.to_string().contains("no such file"), "{error}");
}

#[test]
fn a_message_that_is_not_a_tf_message_names_the_message_and_byte() {
    let dir = scratch("bad-message");
    let bag = dir.join("bag");
    write_transforms(&bag, Storage::Sqlite3, &recording()).expect("writes");
    let db = bag.join("bag_0.db3");
    let connection = rusqlite_connection(&db);
    connection
        .execute(
            "UPDATE messages SET data = substr(data, 1, 30) WHERE id = 3",
            [],
        )
        .expect("cuts one message");
    drop(connection);
    let error = read_transforms(&bag).expect_err("bad message");
    let text = error.to_string();
    assert!(
        text.contains("message 2 on /tf") && text.contains("at byte"),
        "{text}"
    );
}

fn rusqlite_connection(file: &Path) -> rusqlite::Connection {
    rusqlite::Connection::open(file).expect("opens")
}
