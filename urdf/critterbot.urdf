<?xml version="1.0"?>
<!--
  The RLAI Critterbot (thesis §3.3, Figs. 3.3-3.4; SPEC §5) for horde_twin::sim, in primitive
  geometry only. Frame: x forward, y left, z up, metres; the base_link origin is on the floor
  under the body's centre.

  - base_link: the comma-shaped body, a cylinder (r 0.16 m, 0.03-0.28 m high) with a rigid box
    tail sweeping back to the left; 6 kg with three batteries. Its collision shapes are the
    simulator's rigid body.
  - wheel_0..2: omni wheels at 0, 120, 240 degrees CCW from forward, 0.10 m from the centre
    (crate::robot::CRITTERBOT_WHEEL_ANGLES_DEG). Each joint axis points at the centre, so a
    positive rotation drives the rim, and the robot, along (-sin phi, cos phi): the robot seam's
    sign. <dynamics> is the gearbox at the wheel: Coulomb friction (N m) and damping
    (N m s/rad). The simulator models traction itself, so the wheels' own shapes never touch
    the floor.
  - Sensor frames (fixed joints, no geometry): each sensor looks along its frame's +x.
    ir_distance_0..9, light_0..3, ir_light_0..7, thermal_0..7, imu, magnetometer,
    charge_contacts. ir_distance_5 sits on the tail's tip and looks back along it;
    ir_distance_7 looks straight right (the wall follower's side sensor).
  The dimensions are this crate's estimates from the photographs; the thesis gives none.
-->
<robot name="critterbot">
  <material name="aluminium"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="rubber"><color rgba="0.1 0.1 0.1 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="-0.012 0.004 0.13" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.07" ixy="0" ixz="0" iyy="0.07" iyz="0" izz="0.085"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.16" length="0.25"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual>
      <origin xyz="-0.19 0.07 0.09" rpy="0 0 -0.45"/>
      <geometry><box size="0.14 0.06 0.10"/></geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.16" length="0.25"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.19 0.07 0.09" rpy="0 0 -0.45"/>
      <geometry><box size="0.14 0.06 0.10"/></geometry>
    </collision>
  </link>
  <link name="wheel_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00009" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.025"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="wheel_0_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_0"/>
    <origin xyz="0.100000 0.000000 0.035" rpy="0 0 0.0000000000000000"/>
    <axis xyz="-1 0 0"/>
    <dynamics damping="0.008" friction="0.08"/>
  </joint>
  <link name="wheel_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00009" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.025"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="wheel_1_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_1"/>
    <origin xyz="-0.050000 0.086603 0.035" rpy="0 0 2.0943951023931953"/>
    <axis xyz="-1 0 0"/>
    <dynamics damping="0.008" friction="0.08"/>
  </joint>
  <link name="wheel_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00009" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.025"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="wheel_2_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_2"/>
    <origin xyz="-0.050000 -0.086603 0.035" rpy="0 0 4.1887902047863905"/>
    <axis xyz="-1 0 0"/>
    <dynamics damping="0.008" friction="0.08"/>
  </joint>
  <link name="ir_distance_0"/>
  <joint name="ir_distance_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_0"/>
    <origin xyz="0.1500 0.0000 0.1200" rpy="0 0 0.000000"/>
  </joint>
  <link name="ir_distance_1"/>
  <joint name="ir_distance_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_1"/>
    <origin xyz="0.1299 0.0750 0.1200" rpy="0 0 0.523599"/>
  </joint>
  <link name="ir_distance_2"/>
  <joint name="ir_distance_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_2"/>
    <origin xyz="0.0750 0.1299 0.1200" rpy="0 0 1.047198"/>
  </joint>
  <link name="ir_distance_3"/>
  <joint name="ir_distance_3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_3"/>
    <origin xyz="0.0000 0.1500 0.1200" rpy="0 0 1.570796"/>
  </joint>
  <link name="ir_distance_4"/>
  <joint name="ir_distance_4_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_4"/>
    <origin xyz="-0.0964 0.1149 0.1200" rpy="0 0 2.268928"/>
  </joint>
  <link name="ir_distance_5"/>
  <joint name="ir_distance_5_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_5"/>
    <origin xyz="-0.2550 0.1000 0.0900" rpy="0 0 2.696534"/>
  </joint>
  <link name="ir_distance_6"/>
  <joint name="ir_distance_6_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_6"/>
    <origin xyz="-0.1410 -0.0513 0.1200" rpy="0 0 3.490659"/>
  </joint>
  <link name="ir_distance_7"/>
  <joint name="ir_distance_7_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_7"/>
    <origin xyz="-0.0000 -0.1500 0.1200" rpy="0 0 4.712389"/>
  </joint>
  <link name="ir_distance_8"/>
  <joint name="ir_distance_8_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_8"/>
    <origin xyz="0.0750 -0.1299 0.1200" rpy="0 0 5.235988"/>
  </joint>
  <link name="ir_distance_9"/>
  <joint name="ir_distance_9_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_distance_9"/>
    <origin xyz="0.1299 -0.0750 0.1200" rpy="0 0 5.759587"/>
  </joint>
  <link name="light_0"/>
  <joint name="light_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="light_0"/>
    <origin xyz="0.1200 0.0000 0.2850" rpy="0 0 0.000000"/>
  </joint>
  <link name="light_1"/>
  <joint name="light_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="light_1"/>
    <origin xyz="0.0000 0.1200 0.2850" rpy="0 0 1.570796"/>
  </joint>
  <link name="light_2"/>
  <joint name="light_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="light_2"/>
    <origin xyz="-0.1200 0.0000 0.2850" rpy="0 0 3.141593"/>
  </joint>
  <link name="light_3"/>
  <joint name="light_3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="light_3"/>
    <origin xyz="-0.0000 -0.1200 0.2850" rpy="0 0 4.712389"/>
  </joint>
  <link name="ir_light_0"/>
  <joint name="ir_light_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_light_0"/>
    <origin xyz="0.1300 0.0000 0.2850" rpy="0 0 0.000000"/>
  </joint>
  <link name="ir_light_1"/>
  <joint name="ir_light_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_light_1"/>
    <origin xyz="0.0919 0.0919 0.2850" rpy="0 0 0.785398"/>
  </joint>
  <link name="ir_light_2"/>
  <joint name="ir_light_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_light_2"/>
    <origin xyz="0.0000 0.1300 0.2850" rpy="0 0 1.570796"/>
  </joint>
  <link name="ir_light_3"/>
  <joint name="ir_light_3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_light_3"/>
    <origin xyz="-0.0919 0.0919 0.2850" rpy="0 0 2.356194"/>
  </joint>
  <link name="ir_light_4"/>
  <joint name="ir_light_4_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_light_4"/>
    <origin xyz="-0.1300 0.0000 0.2850" rpy="0 0 3.141593"/>
  </joint>
  <link name="ir_light_5"/>
  <joint name="ir_light_5_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_light_5"/>
    <origin xyz="-0.0919 -0.0919 0.2850" rpy="0 0 3.926991"/>
  </joint>
  <link name="ir_light_6"/>
  <joint name="ir_light_6_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_light_6"/>
    <origin xyz="-0.0000 -0.1300 0.2850" rpy="0 0 4.712389"/>
  </joint>
  <link name="ir_light_7"/>
  <joint name="ir_light_7_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ir_light_7"/>
    <origin xyz="0.0919 -0.0919 0.2850" rpy="0 0 5.497787"/>
  </joint>
  <link name="thermal_0"/>
  <joint name="thermal_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thermal_0"/>
    <origin xyz="0.1201 0.0497 0.2850" rpy="0 0 0.392699"/>
  </joint>
  <link name="thermal_1"/>
  <joint name="thermal_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thermal_1"/>
    <origin xyz="0.0497 0.1201 0.2850" rpy="0 0 1.178097"/>
  </joint>
  <link name="thermal_2"/>
  <joint name="thermal_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thermal_2"/>
    <origin xyz="-0.0497 0.1201 0.2850" rpy="0 0 1.963495"/>
  </joint>
  <link name="thermal_3"/>
  <joint name="thermal_3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thermal_3"/>
    <origin xyz="-0.1201 0.0497 0.2850" rpy="0 0 2.748894"/>
  </joint>
  <link name="thermal_4"/>
  <joint name="thermal_4_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thermal_4"/>
    <origin xyz="-0.1201 -0.0497 0.2850" rpy="0 0 3.534292"/>
  </joint>
  <link name="thermal_5"/>
  <joint name="thermal_5_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thermal_5"/>
    <origin xyz="-0.0497 -0.1201 0.2850" rpy="0 0 4.319690"/>
  </joint>
  <link name="thermal_6"/>
  <joint name="thermal_6_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thermal_6"/>
    <origin xyz="0.0497 -0.1201 0.2850" rpy="0 0 5.105088"/>
  </joint>
  <link name="thermal_7"/>
  <joint name="thermal_7_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thermal_7"/>
    <origin xyz="0.1201 -0.0497 0.2850" rpy="0 0 5.890486"/>
  </joint>
  <link name="imu"/>
  <joint name="imu_joint" type="fixed">
    <parent link="base_link"/>
    <child link="imu"/>
    <origin xyz="0.0000 0.0000 0.2800" rpy="0 0 0.000000"/>
  </joint>
  <link name="magnetometer"/>
  <joint name="magnetometer_joint" type="fixed">
    <parent link="base_link"/>
    <child link="magnetometer"/>
    <origin xyz="0.0500 0.0000 0.2850" rpy="0 0 0.000000"/>
  </joint>
  <link name="charge_contacts"/>
  <joint name="charge_contacts_joint" type="fixed">
    <parent link="base_link"/>
    <child link="charge_contacts"/>
    <origin xyz="0.1600 0.0000 0.0600" rpy="0 0 0.000000"/>
  </joint>
</robot>
