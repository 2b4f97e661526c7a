"""ROS 2 bags as their peer writes and reads them: bags written by rosbags (sqlite3 and MCAP)
read by handeye bit for bit and calibrated as the same poses in a file are; bags handeye writes
read by rosbags with the same poses and stamps; damaged bags refused with exit 2."""

import csv
import json
import shutil
import subprocess

import numpy as np
import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

import handeye
from conftest import REPO, plain

TYPES = get_typestore(Stores.ROS2_HUMBLE)
TF = TYPES.types["tf2_msgs/msg/TFMessage"].__msgtype__
STORAGES = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}
EPOCH_NS = 1_700_000_000 * 10**9


def transform(stamp_ns, parent, child, translation, xyzw):
    """A geometry_msgs/TransformStamped of rosbags."""
    t = TYPES.types
    return t["geometry_msgs/msg/TransformStamped"](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9,
                                                   nanosec=stamp_ns % 10**9),
            frame_id=parent),
        child_frame_id=child,
        transform=t["geometry_msgs/msg/Transform"](
            translation=t["geometry_msgs/msg/Vector3"](x=translation[0], y=translation[1],
                                                       z=translation[2]),
            rotation=t["geometry_msgs/msg/Quaternion"](x=xyzw[0], y=xyzw[1], z=xyzw[2],
                                                       w=xyzw[3])))


def write_bag(path, storage, messages):
    """A bag written by rosbags: `messages` are (topic, bag time ns, [transform, ...])."""
    with Writer(path, version=9, storage_plugin=STORAGES[storage]) as writer:
        topics = {name: writer.add_connection(name, TF, typestore=TYPES)
                  for name in ("/tf", "/tf_static")}
        for topic, time_ns, transforms in messages:
            message = TYPES.types[TF](transforms=transforms)
            writer.write(topics[topic], time_ns, TYPES.serialize_cdr(message, TF))


def random_messages(seed):
    """Random transforms on /tf (several per message) and /tf_static."""
    rng = np.random.default_rng(seed)
    out, expected = [], []
    for k in range(40):
        topic = "/tf_static" if k % 10 == 0 else "/tf"
        time_ns = EPOCH_NS + int(rng.integers(0, 10**12))
        batch = []
        for j in range(int(rng.integers(1, 4))):
            q = rng.normal(size=4)
            q /= np.linalg.norm(q)
            p = rng.normal(size=3)
            stamp = time_ns - int(rng.integers(0, 10**6))
            batch.append(transform(stamp, f"frame{j}", f"child{k}_{j}", p, q))
            expected.append((stamp, time_ns, f"frame{j}", f"child{k}_{j}", p, q,
                             topic == "/tf_static"))
        out.append((topic, time_ns, batch))
    # handeye reads in bag-time order, as `ros2 bag play` plays.
    expected.sort(key=lambda e: e[1])
    return out, expected


@pytest.mark.parametrize("storage", sorted(STORAGES))
def test_a_rosbags_bag_reads_back_bit_for_bit(tmp_path, storage):
    messages, expected = random_messages(7)
    bag = tmp_path / "bag"
    write_bag(bag, storage, messages)
    read = handeye.read_bag(bag)
    assert read["stamp_ns"].dtype == np.int64
    np.testing.assert_array_equal(read["stamp_ns"], [e[0] for e in expected])
    np.testing.assert_array_equal(read["bag_time_ns"], [e[1] for e in expected])
    assert read["parent"] == [e[2] for e in expected]
    assert read["child"] == [e[3] for e in expected]
    # Bit for bit: the float64 bytes themselves.
    assert read["translation"].tobytes() == np.array([e[4] for e in expected]).tobytes()
    assert read["rotation_xyzw"].tobytes() == np.array([e[5] for e in expected]).tobytes()
    np.testing.assert_array_equal(read["static"], [e[6] for e in expected])


def merged_rows(path):
    """A merged pose CSV's rows: (t, robot p, robot q wxyz, camera p, camera q wxyz)."""
    rows = []
    for r in csv.DictReader(open(path)):
        pose = lambda prefix: ([float(r[f"{prefix}_p{a}"]) for a in "xyz"],
                               [float(r[f"{prefix}_q{a}"]) for a in "wxyz"])
        rows.append((float(r["t"]), *pose("base_ee_meas"), *pose("cam_target_meas")))
    return rows


def session_bag(path, storage, rows):
    """A session as a ROS cell records it: the robot on base_link -> tool0, the detections on
    camera -> board, each row's two transforms in one /tf message at its stamp."""
    messages = []
    for t, rp, rq, cp, cq in rows:
        ns = EPOCH_NS + round(t * 1e9)
        xyzw = lambda q: [q[1], q[2], q[3], q[0]]
        messages.append(("/tf", ns, [transform(ns, "base_link", "tool0", rp, xyzw(rq)),
                                     transform(ns, "camera", "board", cp, xyzw(cq))]))
    write_bag(path, storage, messages)


def calibrate_json(binary, *args):
    done = subprocess.run([str(binary), "calibrate", *args, "--output", "json"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout)
    for r in answer["results"]:
        r.pop("runtime_us", None)
    answer.pop("inputs")
    return answer


@pytest.mark.parametrize("storage", sorted(STORAGES))
@pytest.mark.parametrize("fixture, setup", [
    ("opencv/e2h_n20_s1001.csv", "eye-to-hand"),
    ("opencv-eye-in-hand/eih_n20_r0.1_t0.5_s1.csv", "eye-in-hand"),
])
def test_a_recorded_session_calibrates_as_its_pose_file_does(tmp_path, handeye_bin, storage,
                                                             fixture, setup):
    poses = REPO / "fixtures" / fixture
    bag = tmp_path / "session"
    session_bag(bag, storage, merged_rows(poses))
    from_bag = calibrate_json(handeye_bin, "--bag", str(bag), "--camera-frame", "camera",
                              "--target-frame", "board", "--setup", setup)
    from_file = calibrate_json(handeye_bin, "--poses", str(poses), "--setup", setup)
    assert from_bag == from_file
    # The Python API gives the same answer.
    in_python = plain(handeye.calibrate_bag(bag, camera_frame="camera", target_frame="board",
                                            setup=setup))
    for r in in_python["results"]:
        r.pop("runtime_us", None)
    in_python.pop("inputs")
    assert in_python == from_file


def test_the_bags_handeye_writes_are_read_by_rosbags(tmp_path, handeye_bin):
    scenario = REPO / "scenarios" / "ci" / "eye-in-hand.toml"
    for storage in sorted(STORAGES):
        out = tmp_path / storage
        subprocess.run([str(handeye_bin), "export", str(scenario), "--method", "mine",
                        "--trials", "1", "--out", str(out), "--bag", storage],
                       check=True, capture_output=True)
        trial = next(out.glob("*/trial-0000"))
        rows = list(csv.DictReader(open(trial / "poses.csv")))
        expected = []
        for r in rows:
            k = int(r["frame"])
            for prefix, parent, child in [("base_ee_meas", "base_link", "tool0"),
                                          ("cam_target_meas", "camera", "target")]:
                if r[f"{prefix}_px"] == "":
                    continue
                p = [float(r[f"{prefix}_p{a}"]) for a in "xyz"]
                q = [float(r[f"{prefix}_q{a}"]) for a in "xyzw"]
                expected.append((k * 10**9, parent, child, p, q))
        got = []
        with Reader(trial / "bag") as reader:
            assert [c.topic for c in reader.connections] == ["/tf", "/tf_static"]
            for connection, time_ns, raw in reader.messages():
                assert connection.topic == "/tf"
                message = TYPES.deserialize_cdr(raw, connection.msgtype)
                for t in message.transforms:
                    stamp = t.header.stamp.sec * 10**9 + t.header.stamp.nanosec
                    assert stamp == time_ns
                    v, q = t.transform.translation, t.transform.rotation
                    got.append((stamp, t.header.frame_id, t.child_frame_id, [v.x, v.y, v.z],
                                [q.x, q.y, q.z, q.w]))
        assert sorted(got, key=lambda g: (g[0], g[1])) == sorted(expected,
                                                                 key=lambda e: (e[0], e[1]))
        # And handeye reads back what rosbags read.
        again = handeye.read_bag(trial / "bag")
        assert len(again["child"]) == len(got)


def run_cli(binary, *args):
    return subprocess.run([str(binary), *args], capture_output=True, text=True)


@pytest.mark.parametrize("storage", sorted(STORAGES))
def test_a_damaged_bag_is_exit_2_naming_the_file(tmp_path, handeye_bin, storage):
    bag = tmp_path / "session"
    session_bag(bag, storage, merged_rows(REPO / "fixtures" / "opencv" / "e2h_n20_s1001.csv"))
    frames = ["--camera-frame", "camera", "--target-frame", "board"]
    # A frame the bag does not have.
    done = run_cli(handeye_bin, "calibrate", "--bag", str(bag), "--camera-frame", "camera_optical",
                   "--target-frame", "board")
    assert done.returncode == 2 and done.stdout == ""
    assert 'frame "camera_optical" is in no transform' in done.stderr, done.stderr
    assert "board, camera, tool0" in done.stderr.replace("base_link, ", "")
    # A truncated storage file.
    (storage_file,) = [f for f in bag.iterdir() if f.name != "metadata.yaml"]
    data = storage_file.read_bytes()
    storage_file.write_bytes(data[: len(data) * 2 // 3])
    done = run_cli(handeye_bin, "calibrate", "--bag", str(bag), *frames)
    assert done.returncode == 2 and done.stdout == ""
    assert storage_file.name in done.stderr, done.stderr
    # doctor says the same.
    done = run_cli(handeye_bin, "doctor", "--bag", str(bag), *frames)
    assert done.returncode == 2 and storage_file.name in done.stderr
    # No metadata.
    (bag / "metadata.yaml").unlink()
    done = run_cli(handeye_bin, "calibrate", "--bag", str(bag), *frames)
    assert done.returncode == 2 and "metadata.yaml" in done.stderr
    with pytest.raises(handeye.HandeyeError, match="metadata.yaml"):
        handeye.read_bag(bag)
    shutil.rmtree(bag)
