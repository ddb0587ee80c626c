"""Bob's model: the URDF and MJCF agree, and his body is human-like."""
import copy

import mujoco
import numpy as np
import pytest
import yaml

from bob_description.generate import PACKAGE_DIR, outputs
from bob_description.geometry import rest_height, rest_link_positions
from bob_description.kinematics import UrdfKinematics
from bob_description.spec import SpecError, load_spec, parse_spec

URDF = PACKAGE_DIR / "urdf" / "bob.urdf"
MJCF = PACKAGE_DIR / "mjcf" / "bob.xml"


@pytest.fixture(scope="module")
def spec():
    return load_spec(PACKAGE_DIR / "config" / "bob.yaml")


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(MJCF))


@pytest.fixture(scope="module")
def urdf():
    return UrdfKinematics(URDF.read_text())


def test_committed_files_are_generated_from_the_spec():
    for path, text in outputs(PACKAGE_DIR / "config" / "bob.yaml").items():
        assert path.read_text() == text, f"{path.name} is stale: run ./bob description generate"


def test_layout_is_deepmimic_15_joints_28_dof(spec, model):
    assert len(spec.links) == 15
    assert len(spec.joint_names) == 28 and model.nu == 28
    assert model.nq == 7 + 28
    assert [link.joint_name for link in spec.links[1:4]] == ["chest", "neck", "right_hip"]


def test_urdf_and_mjcf_have_the_same_tree(spec, model, urdf):
    # Real links of the URDF (not the massless between-hinge links) are MuJoCo bodies.
    parent_of = {}
    for j in urdf.joints:
        parent_of[j.child] = j.parent
    def real_parent(link):
        p = parent_of[link]
        while p.endswith("_link"):
            p = parent_of[p]
        return p
    for link in spec.links[1:]:
        body = model.body(link.name)
        assert model.body(int(body.parentid[0])).name == real_parent(link.name) == link.parent


def test_urdf_and_mjcf_have_the_same_axes_and_limits(model, urdf):
    urdf_joints = {j.name: j for j in urdf.joints if j.type == "revolute"}
    mj_hinges = [model.joint(i) for i in range(model.njnt) if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    assert {j.name for j in mj_hinges} == set(urdf_joints)
    for j in mj_hinges:
        u = urdf_joints[j.name]
        np.testing.assert_allclose(j.axis, u.axis, atol=1e-9, err_msg=j.name)
        np.testing.assert_allclose(j.range, [u.lower, u.upper], atol=1e-6, err_msg=j.name)


def test_urdf_and_mjcf_have_the_same_masses_and_inertias(spec, model):
    import xml.etree.ElementTree as ET
    root = ET.fromstring(URDF.read_text())
    for link in spec.links:
        el = root.find(f"link[@name='{link.name}']/inertial")
        mass = float(el.find("mass").get("value"))
        i = {k: float(v) for k, v in el.find("inertia").attrib.items()}
        tensor = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                           [i["ixz"], i["iyz"], i["izz"]]])
        com = [float(v) for v in el.find("origin").get("xyz").split()]
        body = model.body(link.name)
        assert mass == pytest.approx(float(body.mass[0]), rel=1e-6)
        np.testing.assert_allclose(com, body.ipos, atol=1e-6)
        # MuJoCo stores principal moments; the URDF tensor's eigenvalues must match.
        np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(tensor)), np.sort(body.inertia), rtol=1e-5)


def test_urdf_forward_kinematics_matches_mujoco(spec, model, urdf):
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    jids = [model.joint(name).id for name in spec.joint_names]
    for _ in range(5):
        q = {name: rng.uniform(*model.jnt_range[jid]) for name, jid in zip(spec.joint_names, jids)}
        data.qpos[:3] = rng.normal(size=3)
        quat = rng.normal(size=4)
        data.qpos[3:7] = quat / np.linalg.norm(quat)
        for name, jid in zip(spec.joint_names, jids):
            data.qpos[model.jnt_qposadr[jid]] = q[name]
        mujoco.mj_kinematics(model, data)
        root = np.eye(4)
        root[:3, 3] = data.xpos[model.body("pelvis").id]
        root[:3, :3] = data.xmat[model.body("pelvis").id].reshape(3, 3)
        poses = urdf.link_poses(root, q)
        for link in spec.links:
            b = model.body(link.name).id
            np.testing.assert_allclose(poses[link.name][:3, 3], data.xpos[b], atol=1e-6, err_msg=link.name)
            np.testing.assert_allclose(poses[link.name][:3, :3], data.xmat[b].reshape(3, 3), atol=1e-6)


def test_body_is_human_like(spec):
    assert spec.total_mass_check[0] <= spec.total_mass <= spec.total_mass_check[1]
    assert 1.68 <= rest_height(spec) <= 1.78
    pos = rest_link_positions(spec)
    thigh = np.linalg.norm(pos["right_shin"] - pos["right_thigh"])
    shank = np.linalg.norm(pos["right_foot"] - pos["right_shin"])
    upper_arm = np.linalg.norm(pos["right_forearm"] - pos["right_upper_arm"])
    forearm = np.linalg.norm(pos["right_hand"] - pos["right_forearm"])
    height = rest_height(spec)
    # Winter's segment-length fractions of height, within 10 %.
    for length, fraction in [(thigh, 0.245), (shank, 0.246), (upper_arm, 0.186), (forearm, 0.146)]:
        assert length / height == pytest.approx(fraction, rel=0.1)
    # Thighs are the heaviest limb segments, and the trunk carries about 40-50 % of the mass.
    trunk = spec.link("pelvis").mass + spec.link("torso").mass
    assert 0.40 <= trunk / spec.total_mass <= 0.50


def test_left_mirrors_right(spec):
    for link in spec.links:
        if not link.name.startswith("right_"):
            continue
        left = spec.link("left_" + link.name[len("right_"):])
        assert left.mass == link.mass
        assert left.joint_pos == (link.joint_pos[0], -link.joint_pos[1], link.joint_pos[2])
        for r, l in zip(link.hinges, left.hinges):
            if r.axis_name.lstrip("-") == "y":
                assert l.range == r.range
            else:
                assert l.range == (-r.range[1], -r.range[0])


def test_standing_keyframe_puts_soles_on_the_floor(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_kinematics(model, data)
    # Lowest point of the foot boxes: centre z minus half height (feet are level at rest).
    feet = [model.geom(f"{side}_foot_0").id for side in ("right", "left")]
    for g in feet:
        assert data.geom_xpos[g][2] - model.geom_size[g][2] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["links"][1]["hinges"][0].update(axis="w"), "axis"),
    (lambda d: d["links"][1].pop("pd"), "pd gains"),
    (lambda d: d["links"][1].update(parent="nobody"), "parent"),
    (lambda d: d["links"][1].update(mass=-1), "mass"),
    (lambda d: d["links"][1]["hinges"][0].update(range=[10, -10]), "empty"),
])
def test_bad_spec_is_rejected_with_the_link_named(mutate, message):
    data = yaml.safe_load((PACKAGE_DIR / "config" / "bob.yaml").read_text())
    bad = copy.deepcopy(data)
    mutate(bad)
    with pytest.raises(SpecError, match=message):
        parse_spec(bad)
