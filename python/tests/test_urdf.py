"""URDF arms as their peer computes them: the forward kinematics of the arms pybullet ships
(read from the installed pybullet_data, not copied) equal pinocchio's, from PyPI in the test
venv, over 1000 random configurations each."""

import os

import numpy as np
import pinocchio as pin
import pybullet_data
import pytest

import handeye

ARMS = [
    ("kuka_iiwa/model.urdf", "lbr_iiwa_link_0", "lbr_iiwa_link_7"),
    ("franka_panda/panda.urdf", "panda_link0", "panda_hand"),
    ("xarm/xarm6_robot.urdf", "link_base", "link6"),
]


def rotation_gap_rad(a, b):
    """The angle of a^T b, radians, by pinocchio's log map (an arccos of the trace loses half
    the digits near zero)."""
    return float(np.linalg.norm(pin.log3(a.T @ b)))


@pytest.mark.parametrize("file, base, tip", ARMS)
def test_forward_kinematics_equal_pinocchios(file, base, tip):
    path = os.path.join(pybullet_data.getDataPath(), file)
    chain = handeye.urdf_chain(path, base, tip)
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    names = chain["names"]
    assert all(model.existJointName(n) for n in names), names
    # Random configurations within the limits (continuous joints within a turn).
    rng = np.random.default_rng(2018)
    limits = np.clip(chain["limits"], -np.pi, np.pi)
    q = rng.uniform(limits[:, 0], limits[:, 1], size=(1000, len(names)))
    ours = handeye.urdf_forward(path, base, tip, q)
    base_frame, tip_frame = model.getFrameId(base), model.getFrameId(tip)
    worst_m = worst_rad = 0.0
    for row, mine in zip(q, ours):
        configuration = pin.neutral(model)
        for name, value in zip(names, row):
            joint = model.joints[model.getJointId(name)]
            configuration[joint.idx_q] = value
        pin.framesForwardKinematics(model, data, configuration)
        theirs = (data.oMf[base_frame].inverse() * data.oMf[tip_frame]).homogeneous
        worst_m = max(worst_m, float(np.abs(mine[:3, 3] - theirs[:3, 3]).max()))
        worst_rad = max(worst_rad, rotation_gap_rad(mine[:3, :3], theirs[:3, :3]))
    assert worst_m < 1e-9 and worst_rad < 1e-9, (worst_m, worst_rad)
    print(f"{file}: {len(names)} joints, worst {worst_m:.1e} m, {worst_rad:.1e} rad")


def test_a_xacro_or_a_missing_link_is_refused(tmp_path):
    xacro = tmp_path / "arm.urdf.xacro"
    xacro.write_text('<robot name="a" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
                     '  <xacro:property name="l" value="1"/>\n</robot>\n')
    with pytest.raises(handeye.HandeyeError, match=r"arm.urdf.xacro:2: this is a xacro file.*xacro "):
        handeye.urdf_chain(xacro, "a", "b")
    path = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa/model.urdf")
    with pytest.raises(handeye.HandeyeError, match=r'no link "tool0" \(the links: lbr_iiwa_link_0'):
        handeye.urdf_chain(path, "lbr_iiwa_link_0", "tool0")
