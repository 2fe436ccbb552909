<?xml version="1.0"?>
<!-- A small 3R arm for pinmm's tests, laid out like an industrial arm (its Z up, the pitch
     joints about its own Y, so it mounts with roll = -pi/2): a yaw joint to lock, three
     parallel pitch joints (shoulder, elbow, wrist; the wrist's origin turned 0.3 rad about Y),
     a roll joint to lock, and a tool frame whose x-axis is the approach direction.
     Masses and inertias of a 1 m, 7 kg arm with CoM offsets out of the links' axes and
     products of inertia (the 3D inertia is used whole). -->
<robot name="arm3r">
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0.0" ixz="0.0" iyy="0.004" iyz="0.0" izz="0.003"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.08"/></geometry>
    </visual>
  </link>
  <joint name="base_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0.0 0.0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="80.0" lower="-3.14159" upper="3.14159" velocity="2.0"/>
  </joint>
  <link name="turret">
    <inertial>
      <origin xyz="0.003 0.01 0.04" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.0021" ixy="0.00004" ixz="-0.00002" iyy="0.0019" iyz="0.00006" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.03 0.05" rpy="0 0 0"/>
      <geometry><box size="0.1 0.12 0.1"/></geometry>
    </visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0.0 0.07 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="60.0" lower="-6.28318530718" upper="6.28318530718" velocity="2.0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.012 0.004 0.2" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0452" ixy="0.0003" ixz="-0.0011" iyy="0.0461" iyz="0.0004" izz="0.0047"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.0 -0.06 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="40.0" lower="-3.14159265359" upper="3.14159265359" velocity="2.5"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="-0.008 -0.003 0.17" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0213" ixy="-0.0002" ixz="0.0006" iyy="0.0219" iyz="-0.0003" izz="0.0024"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.032" length="0.35"/></geometry>
    </visual>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_link"/>
    <origin xyz="0.0 0.0 0.35" rpy="0 0.3 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="12.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.0"/>
  </joint>
  <link name="wrist_link">
    <inertial>
      <origin xyz="0.0 0.02 0.04" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0009" ixy="0.00001" ixz="0.0" iyy="0.0008" iyz="0.00005" izz="0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.08"/></geometry>
    </visual>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_link"/>
    <child link="hand"/>
    <origin xyz="0.0 0.0 0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="8.0" lower="-6.28318530718" upper="6.28318530718" velocity="4.0"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.004 0.0 0.03" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0.0" ixz="0.00002" iyy="0.0004" iyz="0.0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.08 0.03 0.06"/></geometry>
    </visual>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="hand"/>
    <child link="tool"/>
    <origin xyz="0.02 0.0 0.1" rpy="0 -1.5707963267948966 0"/>
  </joint>
  <link name="tool"/>
</robot>
