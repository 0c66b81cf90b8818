"""Write the two files of a small five-bar, the robot of "Your robot from the command line".

The page docs/cli-new-robot.md starts from an empty folder: this script writes
``my_five_bar/five_bar.urdf`` (the spanning tree) and ``my_five_bar/five_bar.yaml``
(actuators, the loop closure at the tip, a pose). Everything after that is done with
``parallel-lqr`` commands, which the page shows and the tests run.

    python examples/my_five_bar_files.py              # writes ./my_five_bar/
    python examples/my_five_bar_files.py --out DIR    # writes DIR/my_five_bar/

Lines holding ``-8<-`` mark the sections the page includes (pymdownx.snippets).
"""

from __future__ import annotations

import argparse
from pathlib import Path

URDF = """\
<!-- -8<- [start:urdf-file] -->
<!-- A small five-bar in the x-y plane (gravity along -y): base pivots at (-0.1, 0) and
     (0.1, 0) m, motors there; proximal links 0.25 m, distal links 0.3 m, 0.2 kg each
     (3 cm x 2 cm bars, centre of mass at mid-length); a 0.3 kg load at the tip, where
     the two distal links meet. The tree is cut at the tip pin (see five_bar.yaml). -->
<robot name="my_five_bar">
  <link name="base_link">
    <visual>
      <origin xyz="0 -0.02 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.3 0.02 0.02"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
  <link name="left_proximal">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="1.33e-5" ixy="0" ixz="0" iyy="0.00105" iyz="0" izz="0.00105"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.02 0.02"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.85 1"/></material>
    </visual>
  </link>
  <link name="left_distal">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="1.33e-5" ixy="0" ixz="0" iyy="0.00151" iyz="0" izz="0.00151"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.02 0.02"/></geometry>
      <material name="lightblue"><color rgba="0.35 0.65 0.95 1"/></material>
    </visual>
  </link>
  <link name="right_proximal">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="1.33e-5" ixy="0" ixz="0" iyy="0.00105" iyz="0" izz="0.00105"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.02 0.02"/></geometry>
      <material name="orange"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <link name="right_distal">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="1.33e-5" ixy="0" ixz="0" iyy="0.00151" iyz="0" izz="0.00151"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.02 0.02"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.2 1"/></material>
    </visual>
  </link>
  <link name="tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="left_motor" type="revolute">
    <parent link="base_link"/>
    <child link="left_proximal"/>
    <origin xyz="-0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="5.0" velocity="30"/>
  </joint>
  <joint name="left_elbow" type="revolute">
    <parent link="left_proximal"/>
    <child link="left_distal"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="right_motor" type="revolute">
    <parent link="base_link"/>
    <child link="right_proximal"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="5.0" velocity="30"/>
  </joint>
  <joint name="right_elbow" type="revolute">
    <parent link="right_proximal"/>
    <child link="right_distal"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="left_distal"/>
    <child link="tip"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
</robot>
<!-- -8<- [end:urdf-file] -->
"""

YAML = """\
# -8<- [start:yaml-file]
# A small five-bar in a vertical plane, motors at the two base pivots,
# a 0.3 kg load at the tip. 4 joints, one point closure: 2 degrees of freedom.
name: my_five_bar
urdf: five_bar.urdf
gravity: [0.0, -9.81, 0.0]        # [m/s^2]
actuated: [left_motor, right_motor]
end_effector: tip                 # where pushes act by default
loop_closures:
  - name: tip_pin
    type: point                   # the cut pin at the tip
    frame_a: left_distal
    offset_a: [0.3, 0.0, 0.0]     # end of the left distal link [m]
    frame_b: right_distal
    offset_b: [0.3, 0.0, 0.0]     # end of the right distal link [m]
poses:
  # The tip at (0, 0.4) m, both elbows pointing outward.
  home: {left_motor: 2.1334, left_elbow: -1.4539, right_motor: 1.0082, right_elbow: 1.4539}
# -8<- [end:yaml-file]
"""


def write_description(folder: Path) -> Path:
    """Write the URDF and the YAML into ``folder`` (made if missing); returns the YAML's path."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in (("five_bar.urdf", URDF), ("five_bar.yaml", YAML)):
        path = folder / name
        if path.exists():  # never write over a user's file
            raise SystemExit(f"{path} exists; remove it or choose another --out")
        path.write_text(text, encoding="utf-8")
    return folder / "five_bar.yaml"


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("."), help="folder to write into (.)")
    parser.add_argument("--quick", action="store_true", help="(no effect: there is nothing to run)")
    args = parser.parse_args()
    yaml_path = write_description(args.out / "my_five_bar")
    print(f"wrote {yaml_path.with_suffix('.urdf')} and {yaml_path}")
