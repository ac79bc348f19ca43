<?xml version="1.0" ?>
<!-- The physics car of cegis: the link tree, joints, masses and wheel collision shapes of
     pybullet_data's racecar.urdf (MIT RACECAR, 1:10 scale; vehicle.py scales it to a full-size
     car and sets real masses), without its sensor links (a lidar and a stereo camera: fixed
     links that cost physics time and carry nothing) and with primitive visual shapes. -->
<robot name="cegis_car">
  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value=".1"/>
      <inertia ixx="0.010609" ixy="0" ixz="0" iyy="0.050409" iyz="0" izz="0.05865"/>
    </inertial>
  </link>
  <link name="chassis">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value=".1"/>
      <inertia ixx="0.010609" ixy="0" ixz="0" iyy="0.050409" iyz="0" izz="0.05865"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.169 0 0.04"/>
      <geometry>
        <box size="0.572 0.2 0.07"/>
      </geometry>
    </visual>
  </link>
  <joint name="base_link_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.05"/>
    <parent link="base_link"/>
    <child link="chassis"/>
  </joint>
  <link name="chassis_inertia">
    <inertial>
      <origin rpy="0 0 0" xyz="0.1477 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.010609" ixy="0" ixz="0" iyy="0.050409" iyz="0" izz="0.05865"/>
    </inertial>
  </link>
  <joint name="chassis_inertia_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="chassis"/>
    <child link="chassis_inertia"/>
  </joint>
  <link name="left_rear_wheel">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.0225"/>
      <mass value="0.34055"/>
      <inertia ixx="0.00026046" ixy="0" ixz="0" iyy="0.00026046" iyz="0" izz="0.00041226"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.0225"/>
      <geometry>
        <cylinder length="0.045" radius="0.05"/>
      </geometry>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.0225"/>
      <geometry>
        <cylinder length="0.045" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_rear_wheel_joint" type="continuous">
    <origin rpy="1.5708 0 0" xyz="0 0.1 0"/>
    <parent link="chassis"/>
    <child link="left_rear_wheel"/>
    <axis xyz="0 0 -1"/>
    <limit effort="10" velocity="100"/>
  </joint>
  <link name="right_rear_wheel">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.0225"/>
      <mass value="0.34055"/>
      <inertia ixx="0.00026046" ixy="0" ixz="0" iyy="0.00026046" iyz="0" izz="0.00041226"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.0225"/>
      <geometry>
        <cylinder length="0.045" radius="0.05"/>
      </geometry>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.0225"/>
      <geometry>
        <cylinder length="0.045" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_rear_wheel_joint" type="continuous">
    <origin rpy="1.5708 0 0" xyz="0 -0.1 0"/>
    <parent link="chassis"/>
    <child link="right_rear_wheel"/>
    <axis xyz="0 0 -1"/>
    <limit effort="10" velocity="100"/>
  </joint>
  <link name="left_steering_hinge">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.100"/>
      <inertia ixx="4E-06" ixy="0" ixz="0" iyy="4E-06" iyz="0" izz="4E-06"/>
    </inertial>
  </link>
  <joint name="left_steering_hinge_joint" type="revolute">
    <origin rpy="0 1.5708 0" xyz="0.325 0.1 0"/>
    <parent link="chassis"/>
    <child link="left_steering_hinge"/>
    <axis xyz="-1 0 0"/>
    <limit effort="10" lower="-1.0" upper="1.0" velocity="100"/>
  </joint>
  <link name="left_front_wheel">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.0225"/>
      <mass value="0.34055"/>
      <inertia ixx="0.00026046" ixy="0" ixz="0" iyy="0.00026046" iyz="0" izz="0.00041226"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.0225"/>
      <geometry>
        <cylinder length="0.045" radius="0.05"/>
      </geometry>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.0225"/>
      <geometry>
        <cylinder length="0.045" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_front_wheel_joint" type="continuous">
    <origin rpy="1.5708 0 0" xyz="0 0 0"/>
    <parent link="left_steering_hinge"/>
    <child link="left_front_wheel"/>
    <axis xyz="0 0 -1"/>
    <limit effort="10" velocity="100"/>
  </joint>
  <link name="right_steering_hinge">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.100"/>
      <inertia ixx="4E-06" ixy="0" ixz="0" iyy="4E-06" iyz="0" izz="4E-06"/>
    </inertial>
  </link>
  <joint name="right_steering_hinge_joint" type="continuous">
    <origin rpy="0 1.5708 0" xyz="0.325 -0.1 0"/>
    <parent link="chassis"/>
    <child link="right_steering_hinge"/>
    <axis xyz="-1 0 0"/>
    <limit effort="10" lower="-1.0" upper="1.0" velocity="100"/>
  </joint>
  <link name="right_front_wheel">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.0225"/>
      <mass value="0.34055"/>
      <inertia ixx="0.00026046" ixy="0" ixz="0" iyy="0.00026046" iyz="0" izz="0.00041226"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.0225"/>
      <geometry>
        <cylinder length="0.045" radius="0.05"/>
      </geometry>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.0225"/>
      <geometry>
        <cylinder length="0.045" radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_front_wheel_joint" type="continuous">
    <origin rpy="1.5708 0 0" xyz="0 0 0"/>
    <parent link="right_steering_hinge"/>
    <child link="right_front_wheel"/>
    <axis xyz="0 0 -1"/>
    <limit effort="10" velocity="100"/>
  </joint>
</robot>
