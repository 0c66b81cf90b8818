"""The SDF reader: Cassie's leg from example-robot-data, and small hand-written loops."""

from __future__ import annotations

import subprocess
import sys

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


def test_generator_reproduces_the_shipped_cassie_leg(tmp_path):
    out = tmp_path / "leg.urdf"
    subprocess.run(
        [sys.executable, str(ROOT / "robots" / "cassie_leg" / "generate.py"), "--output", str(out)],
        check=True,
        capture_output=True,
    )
    assert out.read_text() == (ROOT / "robots" / "cassie_leg" / "cassie_leg.urdf").read_text()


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
