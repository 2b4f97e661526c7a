//! Cross-checks against OpenCV 5.1 on the three eye-to-hand fixture sets (fixtures/opencv).

use handeye_solver::{
    HandEyeTransforms, Method, Pose, PosePair, SolveOptions, calibrate_from_poses,
};
use nalgebra::{Matrix4, Quaternion, Translation3, UnitQuaternion};

use super::common::{
    OPENCV_REFERENCES, fixture_dir, fixture_sets, json_matrix, json_pairs, json_pose,
};

/// Reads the merged pose CSV (`<stem>.csv`): measured robot and board poses, quaternions (w,x,y,z).
fn read_pairs(stem: &str) -> Vec<PosePair> {
    let text = std::fs::read_to_string(fixture_dir().join(format!("{stem}.csv"))).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let pose = |row: &[f64], prefix: &str| {
        let g = |s: &str| row[col(&format!("{prefix}_{s}"))];
        Pose::from_parts(
            Translation3::new(g("px"), g("py"), g("pz")),
            UnitQuaternion::from_quaternion(Quaternion::new(g("qw"), g("qx"), g("qy"), g("qz"))),
        )
    };
    lines
        .map(|l| {
            let row: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            PosePair {
                base_from_flange: pose(&row, "base_ee_meas"),
                cam_from_target: pose(&row, "cam_target_meas"),
            }
        })
        .collect()
}

struct Reference {
    truth: HandEyeTransforms,
    opencv: serde_json::Value,
}

fn reference(stem: &str) -> Reference {
    let text = std::fs::read_to_string(fixture_dir().join(format!("{stem}_opencv.json"))).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    Reference {
        truth: HandEyeTransforms {
            base_from_cam: json_pose(&json["ground_truth"]["T_base_cam"]),
            flange_from_target: json_pose(&json["ground_truth"]["T_ee_target"]),
        },
        opencv: json["methods"].clone(),
    }
}

#[test]
fn noise_free_set_matches_opencv_within_1e_9() {
    let stem = "e2h_n20_s1001";
    let pairs = read_pairs(stem);
    let reference = reference(stem);
    for (method, cv) in OPENCV_REFERENCES {
        let ours = calibrate_from_poses(method, &pairs, &SolveOptions::default()).unwrap();
        let theirs = &reference.opencv[cv];
        for (key, pose) in [
            ("T_base_cam", ours.transforms.base_from_cam),
            ("T_ee_target", ours.transforms.flange_from_target),
        ] {
            let diff = (pose.to_homogeneous() - json_matrix(&theirs[key])).amax();
            assert!(
                diff < 1e-9,
                "{method} vs {cv} {key}: max entry difference {diff:e}"
            );
        }
    }
    // Shiu-Ahmad has no OpenCV twin: check it against the truth.
    let shiu = calibrate_from_poses(Method::ShiuAhmad, &pairs, &SolveOptions::default()).unwrap();
    let e = shiu.errors_against(&reference.truth);
    assert!(
        e.base_cam_rot_deg < 1e-7 && e.base_cam_trans_mm < 1e-6,
        "{e:?}"
    );
}

/// Largest entry difference of two poses as 4x4 matrices (rotation entries, metres).
fn entry_difference(a: &Pose, b: &Matrix4<f64>) -> f64 {
    (a.to_homogeneous() - b).amax()
}

/// Every OpenCV method equals OpenCV 5.1 to 1e-9 (entries, metres) on the noisy sets: the
/// shared s1002 / s1003 sets and the 38 sets of `fixtures/opencv-noisy` (N = 3 to 200, 0.01 to
/// 1 deg and 0.1 to 5 mm of noise, two seeds), wherever OpenCV's answer is sound; Shiu-Ahmad
/// equals the independent Python implementation (`peers/shiu_ahmad.py`) to the same tolerance.
/// Where OpenCV's answer is not sound (its Tsai with fewer than two motions between 17 and 116
/// deg returns the identity) ours is still within 20 deg of the truth.
#[test]
fn every_method_equals_its_reference_on_noisy_data() {
    let mut compared = 0usize;
    let mut worst = 0.0f64;
    let mut unsound = Vec::new();
    let check = |stem: &str,
                 method: Method,
                 pairs: &[PosePair],
                 theirs: &serde_json::Value,
                 truth: &HandEyeTransforms,
                 worst: &mut f64|
     -> bool {
        let ours = calibrate_from_poses(method, pairs, &SolveOptions::default())
            .unwrap_or_else(|e| panic!("{stem} {method}: {e}"));
        if theirs.get("sound").and_then(|v| v.as_bool()) == Some(false) {
            let e = ours.errors_against(truth);
            assert!(e.base_cam_rot_deg < 20.0, "{stem} {method}: {e:?}");
            return false;
        }
        for (key, pose) in [
            ("T_base_cam", ours.transforms.base_from_cam),
            ("T_ee_target", ours.transforms.flange_from_target),
        ] {
            if let Some(m) = theirs
                .get(key)
                .filter(|_| key == "T_base_cam" || matches!(method, Method::Shah | Method::Li))
            {
                let diff = entry_difference(&pose, &json_matrix(m));
                *worst = worst.max(diff);
                assert!(
                    diff < 1e-9,
                    "{stem} {method} {key}: max entry difference {diff:e}"
                );
            }
        }
        true
    };
    for stem in ["e2h_n20_s1002", "e2h_n20_s1003"] {
        let pairs = read_pairs(stem);
        let reference = reference(stem);
        for (method, cv) in OPENCV_REFERENCES {
            compared += usize::from(check(
                stem,
                method,
                &pairs,
                &reference.opencv[cv],
                &reference.truth,
                &mut worst,
            ));
        }
    }
    let sets = fixture_sets(&fixture_dir().join("../opencv-noisy"));
    assert_eq!(sets.len(), 38, "fixtures in opencv-noisy");
    for (stem, json) in sets {
        let pairs = json_pairs(&json);
        let truth = HandEyeTransforms {
            base_from_cam: json_pose(&json["truth"]["T_base_cam"]),
            flange_from_target: json_pose(&json["truth"]["T_ee_target"]),
        };
        let references = OPENCV_REFERENCES
            .iter()
            .copied()
            .chain([(Method::ShiuAhmad, "py_SHIU_AHMAD")]);
        for (method, name) in references {
            if check(
                &stem,
                method,
                &pairs,
                &json["methods"][name],
                &truth,
                &mut worst,
            ) {
                compared += 1;
            } else {
                unsound.push(format!("{stem} {name}"));
            }
        }
    }
    println!(
        "{compared} answers equal to the reference, largest entry difference {worst:.2e}; \
         not sound in the reference: {unsound:?}"
    );
    assert!(compared >= 240, "{compared}");
}

/// With 3 of 20 stations (15 %) replaced by gross outliers (the board pose of another frame, a
/// 30 deg / 200 mm error, a robot pose in millimetres), `calibrate_robust` rejects exactly those
/// and every method's `T_base_cam` errors stay within 2x of its errors on the clean data.
#[test]
fn robust_calibration_rejects_planted_outliers() {
    use handeye_solver::{RobustOptions, calibrate_robust};
    use nalgebra::Vector3;
    let stem = "e2h_n20_s1002";
    let clean = read_pairs(stem);
    let truth = reference(stem).truth;
    let mut dirty = clean.clone();
    dirty[3].cam_from_target = clean[11].cam_from_target;
    dirty[8].cam_from_target *= Pose::from_parts(
        Translation3::new(0.2, 0.0, 0.0),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 30f64.to_radians(), 0.0)),
    );
    dirty[15].base_from_flange.translation.vector *= 1000.0;
    let options = SolveOptions::default();
    for (method, _) in OPENCV_REFERENCES {
        let plain = calibrate_from_poses(method, &clean, &options)
            .unwrap()
            .errors_against(&truth);
        let robust = calibrate_robust(method, &dirty, &options, &RobustOptions::default()).unwrap();
        let e = robust.solution.errors_against(&truth);
        println!(
            "{method}: clean {:.4} deg {:.3} mm; robust on dirty {:.4} deg {:.3} mm, rejected {:?}",
            plain.base_cam_rot_deg,
            plain.base_cam_trans_mm,
            e.base_cam_rot_deg,
            e.base_cam_trans_mm,
            robust.rejected
        );
        assert_eq!(robust.rejected, vec![3, 8, 15], "{method}");
        assert!(
            e.base_cam_rot_deg <= 2.0 * plain.base_cam_rot_deg.max(1e-3),
            "{method}"
        );
        assert!(
            e.base_cam_trans_mm <= 2.0 * plain.base_cam_trans_mm.max(1e-2),
            "{method}"
        );
    }
}

/// `diagnose` on `e2h_n20_s1002` with each classic mistake planted names that mistake; on the
/// data as it is (and on noise-free data) it finds nothing; motions about one axis are reported
/// as degenerate.
#[test]
fn diagnose_names_each_planted_mistake() {
    use handeye_solver::PosePair;
    use handeye_solver::diagnose::{Mistake, diagnose};
    use nalgebra::{Quaternion, Vector3};
    let good = read_pairs("e2h_n20_s1002");
    for stem in ["e2h_n20_s1001", "e2h_n20_s1002", "e2h_n20_s1003"] {
        let d = diagnose(&read_pairs(stem));
        assert!(d.consistent(), "{stem}: {d:?}");
    }
    let swap = |p: &Pose| {
        let q = p.rotation.quaternion();
        // Stored (x, y, z, w), read as (w, x, y, z).
        Pose::from_parts(
            p.translation,
            UnitQuaternion::from_quaternion(Quaternion::new(q.i, q.j, q.k, q.w)),
        )
    };
    let mm = |p: &Pose| {
        let mut p = *p;
        p.translation.vector *= 1000.0;
        p
    };
    let corrupt =
        |robot: &dyn Fn(&Pose) -> Pose, camera: &dyn Fn(&Pose) -> Pose| -> Vec<PosePair> {
            good.iter()
                .map(|p| PosePair {
                    base_from_flange: robot(&p.base_from_flange),
                    cam_from_target: camera(&p.cam_from_target),
                })
                .collect()
        };
    let id = |p: &Pose| *p;
    let inv = |p: &Pose| p.inverse();
    let mut shifted: Vec<PosePair> = good.clone();
    for i in 0..shifted.len() - 1 {
        shifted[i].cam_from_target = good[i + 1].cam_from_target;
    }
    shifted.pop();
    let cases: Vec<(&str, Vec<PosePair>, Mistake)> = vec![
        ("robot inverted", corrupt(&inv, &id), Mistake::RobotInverted),
        (
            "camera inverted / eye-in-hand",
            corrupt(&id, &inv),
            Mistake::CameraInverted,
        ),
        (
            "robot quaternion order",
            corrupt(&swap, &id),
            Mistake::RobotQuaternionOrder,
        ),
        (
            "camera quaternion order",
            corrupt(&id, &swap),
            Mistake::CameraQuaternionOrder,
        ),
        ("dropped frame", shifted, Mistake::ShiftedPairing(-1)),
        (
            "robot in millimetres",
            corrupt(&mm, &id),
            Mistake::RobotMillimetres,
        ),
        (
            "camera in millimetres",
            corrupt(&id, &mm),
            Mistake::CameraMillimetres,
        ),
        (
            "both quaternion orders",
            corrupt(&swap, &swap),
            Mistake::BothQuaternionOrder,
        ),
        (
            "both in millimetres",
            corrupt(&mm, &mm),
            Mistake::BothMillimetres,
        ),
    ];
    // Camera translations 1.5x the robot's (a board of another size): no fix names it, and the
    // scatter that explains a residual is measured after the best scale between the streams'
    // screw pitches, so the mismatch the scale makes does not explain itself away.
    let scaled = corrupt(&id, &|p: &Pose| {
        let mut p = *p;
        p.translation.vector *= 1.5;
        p
    });
    let d = diagnose(&scaled);
    println!(
        "camera translations 1.5x: residual {:?} m, explained {} m",
        d.residual_m, d.explained_m
    );
    assert!(!d.consistent() && !d.residual_explained(), "{d:?}");
    // Honest noise up to 1 deg / 5 mm per axis on both streams is consistent, eye-to-hand and
    // eye-in-hand, at 5 to 200 stations: the scale-fitted scatter does not shrink with it.
    for (dir, setup) in [
        ("../opencv-noisy", handeye_solver::SetUp::EyeToHand),
        ("../opencv-eye-in-hand", handeye_solver::SetUp::EyeInHand),
    ] {
        for (stem, json) in super::common::fixture_sets(&super::common::fixture_dir().join(dir)) {
            if stem.contains("_n3_") {
                continue; // three stations: below doctor's four
            }
            let d = handeye_solver::diagnose::diagnose_as(setup, &super::common::json_pairs(&json));
            assert!(d.consistent(), "{stem}: {d:?}");
        }
    }
    for (name, data, expected) in cases {
        let d = diagnose(&data);
        println!(
            "{name}: {:?} (as given {:.3} deg)",
            d.mistake, d.angle_mismatch_deg
        );
        assert_eq!(d.mistake.map(|m| m.0), Some(expected), "{name}: {d:?}");
    }
    // Eye-in-hand each fix is made on the streams as given, not on the eye-to-hand form whose
    // robot poses are inverted (where a reordered quaternion cannot be put right): the
    // quaternion order of either stream or both is named, and the data as it is is consistent.
    use handeye_solver::SetUp;
    use handeye_solver::diagnose::diagnose_as;
    let eih = read_pairs("../opencv-eye-in-hand/eih_n20_r0.1_t0.5_s1");
    let d = diagnose_as(SetUp::EyeInHand, &eih);
    assert!(d.consistent(), "eye-in-hand as it is: {d:?}");
    let planted = |robot: &dyn Fn(&Pose) -> Pose, camera: &dyn Fn(&Pose) -> Pose| {
        eih.iter()
            .map(|p| PosePair {
                base_from_flange: robot(&p.base_from_flange),
                cam_from_target: camera(&p.cam_from_target),
            })
            .collect::<Vec<_>>()
    };
    for (name, data, expected) in [
        ("robot", planted(&swap, &id), Mistake::RobotQuaternionOrder),
        (
            "camera",
            planted(&id, &swap),
            Mistake::CameraQuaternionOrder,
        ),
        ("both", planted(&swap, &swap), Mistake::BothQuaternionOrder),
    ] {
        let d = diagnose_as(SetUp::EyeInHand, &data);
        assert_eq!(
            d.mistake.map(|m| m.0),
            Some(expected),
            "eye-in-hand {name}: {d:?}"
        );
        assert!(!d.consistent(), "eye-in-hand {name}");
    }
    // Degenerate motions: every station turns about the flange z axis, or none turns at all.
    let truth = reference("e2h_n20_s1002").truth;
    let observe = |flanges: &mut dyn Iterator<Item = Pose>| -> Vec<PosePair> {
        flanges
            .map(|a| PosePair {
                base_from_flange: a,
                cam_from_target: truth.base_from_cam.inverse() * a * truth.flange_from_target,
            })
            .collect()
    };
    let home = good[0].base_from_flange;
    for (name, turn, expected) in [
        ("one axis", 0.1, "one axis"),
        ("translations only", 0.0, "only translates"),
    ] {
        let degenerate = observe(&mut (0..8).map(|i| {
            home * Pose::from_parts(
                Translation3::new(0.01 * i as f64, 0.004 * (i % 3) as f64, 0.0),
                UnitQuaternion::from_scaled_axis(Vector3::z() * (turn * i as f64)),
            )
        }));
        let d = diagnose(&degenerate);
        println!("{name}: {:?}", d.degeneracy);
        let g = d.degeneracy.expect("degenerate motions");
        assert!(g.problem.contains(expected), "{name}: {g:?}");
        assert!(g.translation_condition < 1e-6, "{name}: {g:?}");
        // The suggested stations cure it: with them every method's translation is observable.
        assert_eq!(g.add_stations.len(), 2);
        assert!(g.condition_after > 0.05, "{name}: {g:?}");
        let cured = observe(
            &mut degenerate
                .iter()
                .map(|p| p.base_from_flange)
                .chain(g.add_stations.iter().copied()),
        );
        let cured_diagnosis = diagnose(&cured);
        assert!(cured_diagnosis.consistent(), "{name}: {cured_diagnosis:?}");
        let s = calibrate_from_poses(Method::ParkMartin, &cured, &SolveOptions::default())
            .expect("the cured set solves");
        let error = (s.transforms.base_from_cam.translation.vector
            - truth.base_from_cam.translation.vector)
            .norm();
        assert!(error < 1e-9, "{name}: {error:e}");
    }
}

/// An answer checked against its stations' data: the truth (noise-free and on the noisy
/// fixtures, as Park-Martin answers them) raises nothing; each mistake a client makes with the
/// truth is named, and undoing it gives the truth back.
#[test]
fn suspect_answers_name_the_client_mistake_and_correct_ones_pass() {
    use handeye_solver::HandEyeTransforms;
    use handeye_solver::diagnose::{AnswerMistake, suspect_answer};
    for stem in ["e2h_n20_s1001", "e2h_n20_s1002", "e2h_n20_s1003"] {
        let pairs = read_pairs(stem);
        let truth = reference(stem).truth;
        let answered = calibrate_from_poses(Method::ParkMartin, &pairs, &SolveOptions::default())
            .expect("the fixture solves")
            .transforms;
        for answer in [truth, answered] {
            assert_eq!(suspect_answer(&pairs, &answer), None, "{stem}");
        }
        for mistake in AnswerMistake::ALL {
            // Each mistake is its own inverse, so applying it makes the wrong answer.
            let wrong: HandEyeTransforms = mistake.undo(&answered);
            let s = suspect_answer(&pairs, &wrong).expect("a wrong answer is suspect");
            assert_eq!(s.mistake, mistake, "{stem}: {s}");
            assert!(s.undone_residual_m * 10.0 < s.residual_m, "{stem}: {s}");
            let undone = s.mistake.undo(&wrong);
            assert!(
                (undone.base_from_cam.to_homogeneous() - answered.base_from_cam.to_homogeneous())
                    .norm()
                    < 1e-12
            );
        }
    }
}

/// `fixtures/regressions/daniilidis-no-real-part.txt`: noise-free pose pairs (a camera mounted
/// without rotation, eye-in-hand's eye-to-hand form) where rounding takes the leading
/// coefficient of OpenCV's Daniilidis quadratic and its larger-norm root is the null vector
/// with no real part. Daniilidis answers the truth (Tsai-Lenz's, to 1e-12), not OpenCV's
/// translation of ~1e14 m.
#[test]
fn daniilidis_never_takes_the_root_without_a_real_part() {
    let path = fixture_dir().join("../regressions/daniilidis-no-real-part.txt");
    let text = std::fs::read_to_string(&path).expect("the regression fixture");
    let pose = |s: &str| {
        let v: Vec<f64> = s.split_whitespace().map(|x| x.parse().unwrap()).collect();
        Pose::from_parts(
            nalgebra::Translation3::new(v[4], v[5], v[6]),
            nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
                v[0], v[1], v[2], v[3],
            )),
        )
    };
    let pairs: Vec<PosePair> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let (a, b) = l.split_once(';').expect("two poses a line");
            PosePair {
                base_from_flange: pose(a),
                cam_from_target: pose(b),
            }
        })
        .collect();
    assert_eq!(pairs.len(), 13);
    let solve = |m| {
        calibrate_from_poses(m, &pairs, &SolveOptions::default())
            .unwrap()
            .transforms
            .base_from_cam
    };
    let (daniilidis, tsai) = (solve(Method::Daniilidis), solve(Method::TsaiLenz));
    let gap = (daniilidis.to_homogeneous() - tsai.to_homogeneous()).amax();
    assert!(gap < 1e-12, "{gap:e}: {daniilidis:?} against {tsai:?}");
}
