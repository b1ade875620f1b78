"""Consistency and sanity checks for the Go1 model files in robots/go1/.

The URDF (Unitree URDF limits) and the MJCF (Menagerie limits) must describe the same robot:
same joints, axes, offsets and inertials. Only the joint limits differ, each matching its published
column; robots/go1/limits.yaml holds the three tables and their intersection.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
import yourdfpy

GO1 = Path(__file__).resolve().parents[2] / "robots" / "go1"
LEGS = ("FR", "FL", "RR", "RL")
PARTS = ("hip", "thigh", "calf")
JOINTS = [f"{leg}_{part}_joint" for leg in LEGS for part in PARTS]
LINKS = ["trunk"] + [f"{leg}_{p}" for leg in LEGS for p in ("hip", "thigh", "calf", "foot")]

# published tables (go1-facts.md); the files and limits.yaml must carry exactly these
URDF_LIMITS = {"hip": (-0.8029, 0.8029), "thigh": (-1.0472, 4.1888), "calf": (-2.6965, -0.9163)}
MJCF_LIMITS = {"hip": (-0.863, 0.863), "thigh": (-0.686, 4.501), "calf": (-2.818, -0.888)}
SDK_LIMITS = {"hip": (-1.047, 1.047), "thigh": (-0.663, 2.966), "calf": (-2.721, -0.837)}
FACTS_MASS = 5.204 + 4 * (0.680 + 1.009 + 0.196)  # 12.744 kg (feet are massless: calf mass includes the foot)
HOME_LEG = (0.0, 0.9, -1.8)
RL_DEFAULT = [-0.1, 0.8, -1.5, 0.1, 0.8, -1.5, -0.1, 1.0, -1.5, 0.1, 1.0, -1.5]  # FR, FL, RR, RL


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return yourdfpy.URDF.load(
        str(GO1 / "go1.urdf"),
        build_scene_graph=True,
        build_collision_scene_graph=False,
        load_meshes=False,
        load_collision_meshes=False,
    )


@pytest.fixture(scope="module")
def mjcf() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(GO1 / "go1.xml"))


@pytest.fixture(scope="module")
def scene() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(GO1 / "scene.xml"))


@pytest.fixture(scope="module")
def limits() -> dict:
    return yaml.safe_load((GO1 / "limits.yaml").read_text())


def _part(joint: str) -> str:
    return joint.split("_")[1]


def _urdf_joint(urdf: yourdfpy.URDF, name: str) -> yourdfpy.Joint:
    return urdf.robot.joints[[j.name for j in urdf.robot.joints].index(name)]


def _mj_joint_names(m: mujoco.MjModel) -> list[str]:
    return [m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] != mujoco.mjtJoint.mjJNT_FREE]


# ----------------------------------------------------------------------------- structure


def test_same_joint_names_and_order(urdf: yourdfpy.URDF, mjcf: mujoco.MjModel) -> None:
    assert list(urdf.actuated_joint_names) == JOINTS
    assert _mj_joint_names(mjcf) == JOINTS
    assert mjcf.joint(0).name == "root" and mjcf.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert mjcf.nq == 7 + 12 and mjcf.nv == 6 + 12


def test_same_links(urdf: yourdfpy.URDF, mjcf: mujoco.MjModel) -> None:
    assert sorted(urdf.link_map) == sorted([*LINKS, "imu_link"])
    assert sorted(mjcf.body(i).name for i in range(1, mjcf.nbody)) == sorted(LINKS)
    imu = _urdf_joint(urdf, "imu_joint")
    assert imu.type == "fixed" and imu.parent == "trunk" and np.allclose(imu.origin, np.eye(4))
    assert np.allclose(mjcf.site("imu").pos, 0) and mjcf.site("imu").bodyid[0] == mjcf.body("trunk").id


def test_same_axes(urdf: yourdfpy.URDF, mjcf: mujoco.MjModel) -> None:
    expected = {"hip": [1, 0, 0], "thigh": [0, 1, 0], "calf": [0, 1, 0]}
    for name in JOINTS:
        uj = _urdf_joint(urdf, name)
        assert uj.type == "revolute"
        np.testing.assert_allclose(uj.axis, expected[_part(name)], atol=1e-12)
        np.testing.assert_allclose(mjcf.joint(name).axis, expected[_part(name)], atol=1e-12)


def test_same_link_offsets(urdf: yourdfpy.URDF, mjcf: mujoco.MjModel) -> None:
    for uj in urdf.robot.joints:
        if uj.name == "imu_joint":
            continue
        body = mjcf.body(uj.child)
        assert mjcf.body(body.parentid[0]).name == uj.parent
        np.testing.assert_allclose(uj.origin[:3, :3], np.eye(3), atol=1e-12)  # no rotated frames
        np.testing.assert_allclose(body.pos, uj.origin[:3, 3], atol=1e-6)
        np.testing.assert_allclose(body.quat, [1, 0, 0, 0], atol=1e-12)
    for name in JOINTS:  # MJCF joints sit at their body origin, like URDF joints
        np.testing.assert_allclose(mjcf.joint(name).pos, 0, atol=1e-12)
    # the published kinematics table
    np.testing.assert_allclose(mjcf.body("FR_hip").pos, [0.1881, -0.04675, 0], atol=1e-6)
    np.testing.assert_allclose(mjcf.body("RL_hip").pos, [-0.1881, 0.04675, 0], atol=1e-6)
    np.testing.assert_allclose(mjcf.body("FL_thigh").pos, [0, 0.08, 0], atol=1e-6)
    np.testing.assert_allclose(mjcf.body("RR_thigh").pos, [0, -0.08, 0], atol=1e-6)
    np.testing.assert_allclose(mjcf.body("FR_calf").pos, [0, 0, -0.213], atol=1e-6)
    np.testing.assert_allclose(mjcf.body("FR_foot").pos, [0, 0, -0.213], atol=1e-6)
    assert mjcf.geom("FR_foot").size[0] == pytest.approx(0.023)


def test_same_inertials(urdf: yourdfpy.URDF, mjcf: mujoco.MjModel) -> None:
    for link in LINKS:
        inertial = urdf.link_map[link].inertial
        body = mjcf.body(link)
        if inertial is None:
            assert link.endswith("_foot") and body.mass[0] == 0
            continue
        assert body.mass[0] == pytest.approx(inertial.mass, abs=1e-9)
        np.testing.assert_allclose(body.ipos, inertial.origin[:3, 3], atol=1e-9)
        np.testing.assert_allclose(inertial.origin[:3, :3], np.eye(3), atol=1e-12)
        np.testing.assert_allclose(np.diag(np.diag(inertial.inertia)), inertial.inertia, atol=1e-15)
        np.testing.assert_allclose(body.inertia, np.diag(inertial.inertia), rtol=1e-9)
        np.testing.assert_allclose(body.iquat, [1, 0, 0, 0], atol=1e-12)
    # COM mirroring: hip x flips front/rear and y left/right; thigh y flips left/right
    assert mjcf.body("FR_hip").ipos[0] < 0 < mjcf.body("RR_hip").ipos[0]
    assert mjcf.body("FL_hip").ipos[1] == -mjcf.body("FR_hip").ipos[1]
    assert mjcf.body("FL_thigh").ipos[1] == -mjcf.body("FR_thigh").ipos[1]


def test_total_mass(urdf: yourdfpy.URDF, mjcf: mujoco.MjModel) -> None:
    urdf_mass = sum(link.inertial.mass for link in urdf.robot.links if link.inertial is not None)
    mjcf_mass = float(mjcf.body_subtreemass[mjcf.body("trunk").id])
    assert urdf_mass == pytest.approx(FACTS_MASS, abs=1e-9)
    assert mjcf_mass == pytest.approx(FACTS_MASS, abs=1e-9)
    assert mjcf_mass == pytest.approx(12.8, abs=0.1)  # "total about 12.8 kg"; the table sums to 12.744


# ----------------------------------------------------------------------------- limits


def test_urdf_limits_are_unitree_urdf_column(urdf: yourdfpy.URDF) -> None:
    velocity = {"hip": 50.0, "thigh": 28.0, "calf": 28.0}
    for name in JOINTS:
        limit = _urdf_joint(urdf, name).limit
        assert (limit.lower, limit.upper) == pytest.approx(URDF_LIMITS[_part(name)], abs=1e-12)
        assert limit.effort == pytest.approx(33.5)
        assert limit.velocity == pytest.approx(velocity[_part(name)])


def test_mjcf_ranges_are_menagerie_column(mjcf: mujoco.MjModel) -> None:
    for name in JOINTS:
        assert mjcf.joint(name).limited[0] == 1
        np.testing.assert_allclose(mjcf.joint(name).range, MJCF_LIMITS[_part(name)], atol=1e-12)


def _as_array(table: dict) -> np.ndarray:
    assert sorted(table) == sorted(PARTS)
    return np.array([table[p] for p in PARTS], dtype=float)


def test_limits_yaml(limits: dict) -> None:
    assert sorted(limits["sources"]) == ["mjcf", "sdk", "urdf"]
    for key, table in (("urdf", URDF_LIMITS), ("mjcf", MJCF_LIMITS), ("sdk", SDK_LIMITS)):
        np.testing.assert_allclose(_as_array(limits["sources"][key]), _as_array(table), atol=1e-12)
    tables = np.stack([_as_array(t) for t in limits["sources"].values()])  # (source, part, lo/hi)
    computed = np.stack([tables[:, :, 0].max(axis=0), tables[:, :, 1].min(axis=0)], axis=1)
    np.testing.assert_allclose(_as_array(limits["intersection"]), computed, atol=1e-12)
    np.testing.assert_allclose(computed, [[-0.8029, 0.8029], [-0.663, 2.966], [-2.6965, -0.9163]], atol=1e-12)
    assert np.all(computed[:, 0] < computed[:, 1])


def test_home_keyframe_inside_ranges(mjcf: mujoco.MjModel, limits: dict) -> None:
    key = mjcf.key("home")
    assert key.qpos.shape == (19,)
    np.testing.assert_allclose(key.qpos[:7], [0, 0, 0.27, 1, 0, 0, 0])
    np.testing.assert_allclose(key.qpos[7:], HOME_LEG * 4)
    lo, hi = mjcf.jnt_range[1:].T
    assert np.all(lo < key.qpos[7:]) and np.all(key.qpos[7:] < hi)
    for name, q in zip(JOINTS, key.qpos[7:], strict=True):  # also inside the default (intersection) box
        a, b = limits["intersection"][_part(name)]
        assert a < q < b


# ----------------------------------------------------------------------------- actuators, sensors


def test_actuators_are_torque_motors(mjcf: mujoco.MjModel) -> None:
    assert mjcf.nu == 12
    assert mjcf.opt.timestep == pytest.approx(0.005)
    peak = {"hip": 23.7, "thigh": 23.7, "calf": 35.55}
    for i, name in enumerate(JOINTS):
        act = mjcf.actuator(i)
        assert act.trntype[0] == mujoco.mjtTrn.mjTRN_JOINT and act.trnid[0] == mjcf.joint(name).id
        assert act.gear[0] == 1 and act.biastype[0] == mujoco.mjtBias.mjBIAS_NONE  # plain motor
        assert act.gaintype[0] == mujoco.mjtGain.mjGAIN_FIXED and act.gainprm[0] == 1
        t = peak[_part(name)]
        np.testing.assert_allclose(act.ctrlrange, [-t, t])
        np.testing.assert_allclose(act.forcerange, [-t, t])
        assert act.ctrllimited[0] and act.forcelimited[0]


def test_imu_sensors(mjcf: mujoco.MjModel) -> None:
    imu = mjcf.site("imu").id
    for name, kind in (
        ("imu_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT),
        ("imu_gyro", mujoco.mjtSensor.mjSENS_GYRO),
        ("imu_acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
    ):
        sensor = mjcf.sensor(name)
        assert sensor.type[0] == kind and sensor.objid[0] == imu


def test_collision_filtering(scene: mujoco.MjModel) -> None:
    floor = scene.geom("floor").id
    colliders = {"trunk", *(f"{leg}_foot" for leg in LEGS)}
    for g in range(scene.ngeom):
        if g == floor:
            continue
        name = scene.geom(g).name
        hits_floor = bool(scene.geom_contype[floor] & scene.geom_conaffinity[g]) or bool(
            scene.geom_contype[g] & scene.geom_conaffinity[floor]
        )
        assert hits_floor == (name in colliders), name
        assert scene.geom_contype[g] == 0  # robot geoms never collide with each other
        if name.endswith("_foot"):
            assert scene.geom_condim[g] == 3 and scene.geom_friction[g][0] == pytest.approx(0.8)


# ----------------------------------------------------------------------------- physics


def _drop_with_pd(m: mujoco.MjModel, q_target: np.ndarray, kp: float, kd: float, seconds: float = 1.0):
    """Reset to the home keyframe and hold q_target with tau = kp (q* - q) - kd qd, clipped to ctrlrange."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    lo, hi = m.actuator_ctrlrange.T
    for _ in range(round(seconds / m.opt.timestep)):
        d.ctrl[:] = np.clip(kp * (q_target - d.qpos[7:]) - kd * d.qvel[6:], lo, hi)
        mujoco.mj_step(m, d)
    up = d.xmat[m.body("trunk").id].reshape(3, 3)[2, 2]  # world-z component of the trunk's z axis
    return float(d.qpos[2]), float(up), float(np.max(np.abs(d.qpos[7:] - q_target))), d


def test_scene_loads(scene: mujoco.MjModel) -> None:
    assert scene.geom("floor").type[0] == mujoco.mjtGeom.mjGEOM_PLANE
    assert scene.nkey == 1 and scene.nu == 12


def test_stands_home_pose_menagerie_gains(scene: mujoco.MjModel) -> None:
    # Kp = 100 is the Menagerie position-actuator gain the "home" keyframe was authored for
    # (Kd = 2 ~ Menagerie's joint damping). Measured: 0.274 m, max joint error 0.055 rad.
    q_home = scene.key("home").qpos[7:].copy()
    height, up, err, d = _drop_with_pd(scene, q_home, kp=100.0, kd=2.0)
    assert height > 0.25 and up > 0.99 and err < 0.1
    assert {scene.geom(c.geom2).name for c in d.contact[: d.ncon]} | {
        scene.geom(c.geom1).name for c in d.contact[: d.ncon]
    } == {"floor", *(f"{leg}_foot" for leg in LEGS)}  # standing on four feet, trunk clear


def test_stands_rl_default_pose_kp20(scene: mujoco.MjModel) -> None:
    # Kp = 20, Kd = 0.5 (legged_gym / walk-these-ways Go1 gains) holding the common RL default pose.
    # Measured: 0.287 m, upright, max joint error 0.34 rad (gravity sag under the soft gain).
    height, up, err, _ = _drop_with_pd(scene, np.array(RL_DEFAULT), kp=20.0, kd=0.5)
    assert height > 0.2 and up > 0.99 and err < 0.4


@pytest.mark.xfail(
    strict=True,
    reason=(
        "physics, not a model bug: at the folded home pose (0.9, -1.8) holding the trunk needs ~5 N m per "
        "knee, so Kp = 20 sags the knees ~0.5 rad and the stance buckles to ~0.175 m with ~22 deg pitch; "
        "Kp = 25 holds 0.225 m, Kp = 30 0.246 m, Kp = 100 0.274 m (all after 1 s)"
    ),
)
def test_stands_home_pose_kp20(scene: mujoco.MjModel) -> None:
    q_home = scene.key("home").qpos[7:].copy()
    height, up, _, _ = _drop_with_pd(scene, q_home, kp=20.0, kd=0.5)
    assert height > 0.2 and up > 0.95
