<?xml version="1.0"?>
<!-- A LIMO-like skid-steer robot (Agilex LIMO user manual): body 322 x 220 x 251 mm,
     wheelbase 200 mm, track 175 mm, wheel radius 45 mm, 4.8 kg in all, four driven wheels.
     The chassis sits between the wheels (220 mm outer width = 175 mm track + 45 mm wheel width).
     Wheels collide as spheres: a point contact whose friction the tracker makes anisotropic
     (low along the axle), so the body can skid-turn in place as the real one does. -->
<robot name="limo">
  <material name="body"><color rgba="0.15 0.35 0.75 1"/></material>
  <material name="tyre"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0192" ixy="0" ixz="0" iyy="0.0346" iyz="0" izz="0.0402"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.138" rpy="0 0 0"/>
      <geometry><box size="0.322 0.130 0.226"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.138" rpy="0 0 0"/>
      <geometry><box size="0.322 0.130 0.226"/></geometry>
    </collision>
  </link>

  <link name="front_left_wheel">
    <inertial><mass value="0.2"/><inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.00012"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.045" length="0.045"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.045"/></geometry></collision>
  </link>
  <link name="front_right_wheel">
    <inertial><mass value="0.2"/><inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.00012"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.045" length="0.045"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.045"/></geometry></collision>
  </link>
  <link name="rear_left_wheel">
    <inertial><mass value="0.2"/><inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.00012"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.045" length="0.045"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.045"/></geometry></collision>
  </link>
  <link name="rear_right_wheel">
    <inertial><mass value="0.2"/><inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.00012"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.045" length="0.045"/></geometry><material name="tyre"/></visual>
    <collision><geometry><sphere radius="0.045"/></geometry></collision>
  </link>

  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="front_left_wheel"/>
    <origin xyz="0.1 0.0875 0.045" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="front_right_wheel"/>
    <origin xyz="0.1 -0.0875 0.045" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="rear_left_wheel"/>
    <origin xyz="-0.1 0.0875 0.045" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="rear_right_wheel"/>
    <origin xyz="-0.1 -0.0875 0.045" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
</robot>
