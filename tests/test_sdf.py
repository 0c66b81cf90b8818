"""The SDF reader: Cassie's leg from example-robot-data, and small hand-written loops."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from parallel_lqr import RobotDescriptionError
from parallel_lqr.sdf import read_sdf

from .conftest import ROOT

LOOP_SDF = """<?xml version="1.0"?>
<sdf version="1.6"><model name="loop">
  <link name="base"><pose>0 0 0 0 0 0</pose></link>
  {links}
  <joint name="j1" type="revolute"><parent>base</parent><child>l1</child>
    <axis><xyz>0 0 1</xyz><limit><lower>-3</lower><upper>3</upper><effort>5</effort></limit></axis></joint>
  <joint name="j2" type="revolute"><parent>l1</parent><child>l2</child><pose>0 0 0 0 0 0</pose>
    <axis><xyz>0 0 1</xyz></axis></joint>
  <joint name="j3" type="revolute"><parent>base</parent><child>l3</child>
    <axis><xyz>0 0 1</xyz></axis></joint>
  <joint name="close" type="{closing}"><parent>l3</parent><child>l2</child><pose>0 0 0 0 0 0</pose>
    <axis><xyz>0 0 1</xyz></axis></joint>
</model></sdf>
"""
LINK = """<link name="{name}"><pose>{pose}</pose><inertial><mass>1</mass>
  <inertia><ixx>0.01</ixx><iyy>0.01</iyy><izz>0.01</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>
  </inertial></link>"""


def loop_sdf(tmp_path, closing):
    links = "".join(
        LINK.format(name=n, pose=p)
        for n, p in (("l1", "0 0 0 0 0 0"), ("l2", "1 0 0 0 0 0"), ("l3", "2 0 0 0 0 0"))
    )
    path = tmp_path / "loop.sdf"
    path.write_text(LOOP_SDF.format(links=links, closing=closing))
    return path


def numbers(text: str) -> np.ndarray | None:
    try:
        return np.array([float(v) for v in text.split()])
    except ValueError:
        return None


def assert_same_urdf(a: ET.Element, b: ET.Element, where: str = "robot", tol: float = 1e-9):
    """Same elements, names and text attributes; numbers within ``tol``, and origins
    compared as rotations (an rpy triple is not unique near pitch = +-pi/2)."""
    assert (a.tag, set(a.attrib)) == (b.tag, set(b.attrib)), where
    for key, va in a.attrib.items():
        vb = b.attrib[key]
        na, nb = numbers(va), numbers(vb)
        if na is None or na.size == 0 or nb is None:
            assert va == vb, (where, key)
        elif key == "rpy":
            ra, rb = pin.rpy.rpyToMatrix(*na), pin.rpy.rpyToMatrix(*nb)
            assert np.abs(ra - rb).max() < tol, (where, key, va, vb)
        else:
            assert np.abs(na - nb).max() < tol, (where, key, va, vb)
    assert len(a) == len(b), where
    for ca, cb in zip(a, b, strict=True):
        if not callable(ca.tag):  # comments
            assert_same_urdf(ca, cb, f"{where}/{ca.tag}[{ca.get('name', '')}]", tol)


def test_generator_reproduces_the_shipped_cassie_leg(tmp_path):
    out = tmp_path / "leg.urdf"
    subprocess.run(
        [sys.executable, str(ROOT / "robots" / "cassie_leg" / "generate.py"), "--output", str(out)],
        check=True,
        capture_output=True,
    )
    shipped = ROOT / "robots" / "cassie_leg" / "cassie_leg.urdf"
    assert_same_urdf(ET.parse(out).getroot(), ET.parse(shipped).getroot())


def test_urdf_comparison_sees_a_moved_origin(tmp_path):
    shipped = (ROOT / "robots" / "cassie_leg" / "cassie_leg.urdf").read_text()
    moved = shipped.replace('xyz="0.053 0 -0.0379"', 'xyz="0.053 0 -0.0378"', 1)
    assert moved != shipped
    with pytest.raises(AssertionError):
        assert_same_urdf(ET.fromstring(moved), ET.fromstring(shipped))


SPATIAL_SDF = """<?xml version="1.0"?>
<sdf version="1.7"><model name="spatial">
  <pose>0.3 -0.2 0.5 0.1 0.2 0.3</pose>
  <link name="base"><pose>0.1 0 0.2 0.3 -0.1 0.4</pose></link>
  {links}
  <joint name="j1" type="revolute"><parent>base</parent><child>l1</child>
    <pose>0.02 0 0.01 0.1 0 0</pose><axis><xyz>0 0 1</xyz></axis></joint>
  <joint name="j2" type="universal"><parent>l1</parent><child>l2</child>
    <axis><xyz>1 0 0</xyz></axis><axis2><xyz>0 1 0</xyz></axis2></joint>
  <joint name="j3" type="prismatic"><parent>l3</parent><child>base</child>
    <axis><xyz expressed_in="__model__">0 1 1</xyz></axis></joint>
  <joint name="rod" type="ball"><parent>l2</parent><child>l3</child><pose>0.01 0.02 0.03 0 0 0</pose></joint>
</model></sdf>
"""
SPATIAL_LINKS = {
    # name: (pose, inertial pose, mass [kg])
    "l1": ("0.4 0.1 0.3 0.2 -0.3 0.5", "0.05 0 0.01 0.1 0.2 0.3", 1.0),
    "l2": ("0.8 0.3 0.2 -0.4 0.1 1.2", "0 0.02 0 0 0 0", 0.7),
}
SPATIAL_QUAT = ("0.6 -0.2 0.4 0.1 0.2 0.3 0.9", "0.01 0 0 0 0 0", 1.3)  # l3, quat_xyzw


def spatial_sdf(tmp_path):
    links = [
        LINK.format(name=n, pose=p)
        .replace("<inertial>", f"<inertial><pose>{c}</pose>")
        .replace("<mass>1</mass>", f"<mass>{m}</mass>")
        for n, (p, c, m) in SPATIAL_LINKS.items()
    ]
    pose, com, mass = SPATIAL_QUAT
    links.append(
        LINK.format(name="l3", pose=pose)
        .replace("<pose>", '<pose rotation_format="quat_xyzw">', 1)
        .replace("<inertial>", f"<inertial><pose>{com}</pose>")
        .replace("<mass>1</mass>", f"<mass>{mass}</mass>")
    )
    path = tmp_path / "spatial.sdf"
    path.write_text(SPATIAL_SDF.format(links="".join(links)))
    return path


def sdf_placement(text: str, quat: bool = False) -> pin.SE3:
    v = [float(x) for x in text.split()]
    if quat:
        rot = pin.Quaternion(v[6], v[3], v[4], v[5]).normalized().matrix()
    else:
        rot = pin.rpy.rpyToMatrix(*v[3:])
    return pin.SE3(rot, np.array(v[:3]))


def test_generated_tree_keeps_the_sdf_masses_and_closes_its_loop_at_zero(tmp_path):
    model = read_sdf(spatial_sdf(tmp_path), root_link="base")
    robot = pin.buildModelFromXML(model.urdf_xml)
    data = robot.createData()
    q0 = np.zeros(robot.nq)
    # centre of mass: from the SDF poses (in the root link's frame) and from the URDF
    root = sdf_placement("0.1 0 0.2 0.3 -0.1 0.4")
    entries = [(sdf_placement(p), sdf_placement(c), m) for p, c, m in SPATIAL_LINKS.values()]
    entries.append((sdf_placement(SPATIAL_QUAT[0], quat=True), sdf_placement(SPATIAL_QUAT[1]), 1.3))
    total = sum(m for _, _, m in entries)
    com = sum(m * (root.inverse() * link * inertial).translation for link, inertial, m in entries)
    np.testing.assert_allclose(pin.centerOfMass(robot, data, q0), com / total, atol=1e-10)
    # the ball joint that closes the loop: both points coincide at the SDF configuration
    (closure,) = model.closures
    assert closure["type"] == "point"
    pin.framesForwardKinematics(robot, data, q0)
    points = [
        data.oMf[robot.getFrameId(closure[f"frame_{s}"])].act(np.array(closure[f"offset_{s}"]))
        for s in "ab"
    ]
    np.testing.assert_allclose(points[0], points[1], atol=1e-10)
    assert model.joint("j2").role == "expanded" and model.joint("j3").reversed


def test_a_zero_quaternion_is_reported_with_its_element(tmp_path):
    path = spatial_sdf(tmp_path)
    path.write_text(path.read_text().replace("0.1 0.2 0.3 0.9", "0 0 0 0"))
    with pytest.raises(RobotDescriptionError, match="link 'l3' <pose>: zero quaternion"):
        read_sdf(path, root_link="base")


@pytest.mark.parametrize("closing, kind", [("ball", "point"), ("revolute", "frame")])
def test_a_joint_that_closes_a_loop_becomes_a_closure(tmp_path, closing, kind):
    if closing == "revolute":
        with pytest.warns(UserWarning):
            model = read_sdf(loop_sdf(tmp_path, closing), root_link="base")
    else:
        model = read_sdf(loop_sdf(tmp_path, closing), root_link="base")
    assert [c["type"] for c in model.closures] == [kind]
    assert "<robot" in model.urdf_xml and 'name="j1"' in model.urdf_xml


def test_unknown_root_link_is_reported(tmp_path):
    with pytest.raises(RobotDescriptionError, match="root_link"):
        read_sdf(loop_sdf(tmp_path, "ball"), root_link="pelvis")


def test_files_with_entities_are_refused(tmp_path):
    path = tmp_path / "evil.sdf"
    path.write_text(
        '<?xml version="1.0"?><!DOCTYPE sdf [<!ENTITY x "y">]><sdf version="1.6"></sdf>'
    )
    with pytest.raises(RobotDescriptionError):
        read_sdf(path, root_link="base")
