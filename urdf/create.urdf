<?xml version="1.0"?>
<!--
  The iRobot Create (thesis 3.2, Fig. 3.1; SPEC 5) for horde_twin::sim, in primitive geometry
  only. Frame: x forward, y left, z up, metres; the base_link origin is on the floor under the
  middle of the wheel axle (the body's centre).

  - base_link: the round body, 0.33 m across and 0.06 m tall over a 0.015 m ground clearance,
    3.6 kg with its battery; its collision cylinder is the simulator's rigid body (and the
    bumper's contacts). The cargo bay is a visual recess at the back; cargo_bay marks where a
    load sits.
  - wheel_left, wheel_right: drive wheels (radius 0.036 m) 0.258 m apart on the axle through
    the centre. Each joint axis is +y, so a positive rotation drives the robot forward.
    <dynamics> is the gearbox at the wheel: Coulomb friction (N m) and damping (N m s/rad).
    The simulator models traction itself, so the wheels' shapes never touch the floor.
  - caster: the front caster wheel, a visual sphere; the simulator reads its contact point.
  - bumper: the front half ring, visual only (the body's collider detects the contacts).
  - Sensor frames (fixed joints, no geometry), each looking along its frame's +x:
    cliff_left, cliff_front_left, cliff_front_right, cliff_right (looking down at the floor
    under the front rim); wall_sensor (on the right of the bumper, looking right);
    ir_receiver (the omnidirectional beacon receiver on top, front); charge_contacts (the
    front of the underside, facing forward); camera (a webcam on a short mast, looking
    forward and 15 degrees down).
  The dimensions follow iRobot's published outline where it gives them; the rest are this
  crate's estimates.
-->
<robot name="create">
  <material name="body"><color rgba="0.82 0.82 0.80 1"/></material>
  <material name="bumper"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="bay"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="sensor"><color rgba="0.2 0.2 0.6 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0.03 0 0.04" rpy="0 0 0"/>
      <mass value="3.6"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.045"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.165" length="0.06"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.165" length="0.06"/></geometry>
    </collision>
  </link>
  <link name="cargo_bay">
    <visual>
      <origin xyz="0 0 0.012" rpy="0 0 0"/>
      <geometry><box size="0.15 0.22 0.03"/></geometry>
      <material name="bay"/>
    </visual>
  </link>
  <joint name="cargo_bay_joint" type="fixed">
    <parent link="base_link"/>
    <child link="cargo_bay"/>
    <origin xyz="-0.02 0 0.066" rpy="0 0 0"/>
  </joint>
  <link name="wheel_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00008" iyz="0" izz="0.00005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.036" length="0.02"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.036" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_left"/>
    <origin xyz="0 0.129 0.036" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.004" friction="0.07"/>
  </joint>
  <link name="wheel_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00008" iyz="0" izz="0.00005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.036" length="0.02"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.036" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_right"/>
    <origin xyz="0 -0.129 0.036" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.004" friction="0.07"/>
  </joint>
  <link name="caster">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
      <material name="rubber"/>
    </visual>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster"/>
    <origin xyz="0.13 0 0.015" rpy="0 0 0"/>
  </joint>
  <link name="bumper">
    <visual>
      <origin xyz="0.160 0 0.045" rpy="0 0 0"/>
      <geometry><box size="0.012 0.085 0.05"/></geometry>
      <material name="bumper"/>
    </visual>
    <visual>
      <origin xyz="0.1386 0.0800 0.045" rpy="0 0 0.5236"/>
      <geometry><box size="0.012 0.085 0.05"/></geometry>
      <material name="bumper"/>
    </visual>
    <visual>
      <origin xyz="0.1386 -0.0800 0.045" rpy="0 0 -0.5236"/>
      <geometry><box size="0.012 0.085 0.05"/></geometry>
      <material name="bumper"/>
    </visual>
    <visual>
      <origin xyz="0.0800 0.1386 0.045" rpy="0 0 1.0472"/>
      <geometry><box size="0.012 0.085 0.05"/></geometry>
      <material name="bumper"/>
    </visual>
    <visual>
      <origin xyz="0.0800 -0.1386 0.045" rpy="0 0 -1.0472"/>
      <geometry><box size="0.012 0.085 0.05"/></geometry>
      <material name="bumper"/>
    </visual>
    <visual>
      <origin xyz="0.0140 0.1594 0.045" rpy="0 0 1.4835"/>
      <geometry><box size="0.012 0.06 0.05"/></geometry>
      <material name="bumper"/>
    </visual>
    <visual>
      <origin xyz="0.0140 -0.1594 0.045" rpy="0 0 -1.4835"/>
      <geometry><box size="0.012 0.06 0.05"/></geometry>
      <material name="bumper"/>
    </visual>
  </link>
  <joint name="bumper_joint" type="fixed">
    <parent link="base_link"/>
    <child link="bumper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- The cliff sensors under the front rim, at 65 and 22 degrees either side of forward,
       0.145 m from the centre, looking straight down. -->
  <link name="cliff_left"/>
  <joint name="cliff_left_joint" type="fixed">
    <parent link="base_link"/>
    <child link="cliff_left"/>
    <origin xyz="0.0613 0.1314 0.015" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="cliff_front_left"/>
  <joint name="cliff_front_left_joint" type="fixed">
    <parent link="base_link"/>
    <child link="cliff_front_left"/>
    <origin xyz="0.1344 0.0543 0.015" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="cliff_front_right"/>
  <joint name="cliff_front_right_joint" type="fixed">
    <parent link="base_link"/>
    <child link="cliff_front_right"/>
    <origin xyz="0.1344 -0.0543 0.015" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="cliff_right"/>
  <joint name="cliff_right_joint" type="fixed">
    <parent link="base_link"/>
    <child link="cliff_right"/>
    <origin xyz="0.0613 -0.1314 0.015" rpy="0 1.5707963267948966 0"/>
  </joint>
  <!-- The side wall sensor: in the bumper's right side, 75 degrees right of forward, looking
       straight right. -->
  <link name="wall_sensor">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.01 0.01 0.01"/></geometry>
      <material name="sensor"/>
    </visual>
  </link>
  <joint name="wall_sensor_joint" type="fixed">
    <parent link="base_link"/>
    <child link="wall_sensor"/>
    <origin xyz="0.0414 -0.1545 0.045" rpy="0 0 -1.5707963267948966"/>
  </joint>
  <link name="ir_receiver">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.012"/></geometry>
      <material name="sensor"/>
    </visual>
  </link>
  <joint name="ir_receiver_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_receiver"/>
    <origin xyz="0.130 0 0.081" rpy="0 0 0"/>
  </joint>
  <link name="charge_contacts"/>
  <joint name="charge_contacts_joint" type="fixed">
    <parent link="base_link"/>
    <child link="charge_contacts"/>
    <origin xyz="0.160 0 0.01" rpy="0 0 0"/>
  </joint>
  <link name="camera_mast">
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.08"/></geometry>
      <material name="bay"/>
    </visual>
  </link>
  <joint name="camera_mast_joint" type="fixed">
    <parent link="base_link"/>
    <child link="camera_mast"/>
    <origin xyz="0.07 0 0.075" rpy="0 0 0"/>
  </joint>
  <link name="camera">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.06 0.03"/></geometry>
      <material name="bumper"/>
    </visual>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="camera_mast"/>
    <child link="camera"/>
    <origin xyz="0.01 0 0.09" rpy="0 0.2617993877991494 0"/>
  </joint>
</robot>
