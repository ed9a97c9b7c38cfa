<?xml version="1.0"?>
<!-- A hand-written test chain for derive/urdf.py (tests/test_urdf_input.py): 5 moving joints, one of
     them locked off the chain, so 4 on it; compared against
     Pinocchio. It holds what the example robots do not:
     - a prismatic joint (j2, along -z: a negative axis) and a continuous one (j4);
     - fixed joints with mass in the middle (l2 -> mid, whose child j3 starts from the merged link) and
       at the end (l4 -> hand -> tcp, the tip);
     - axes off the coordinate axes (j3: 1 1 0, normalised to sqrt(2)/2; j4: 0.6 0 0.8);
     - rpy angles that are no multiples of pi/2 (0.3, 0.7, 0.25, pi/6 written as a double), and ones
       that are (1.5707963267948966, 3.141592653589793), on joint origins and on inertial origins;
     - a moving link without <inertial> whose fixed child carries the mass (l3 -> l3_shell);
     - fixed subtrees off the chain (l2 -> sensor) and in the base's subtree (world -> pedestal: ignored);
     - a revolute joint off the chain (flap_joint) that must be locked;
     - visual, collision, material, transmission and gazebo elements, which are ignored. -->
<robot name="mixed4">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="world"/>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual><geometry><mesh filename="package://nowhere/pedestal.stl"/></geometry></visual>
  </link>
  <joint name="pedestal_joint" type="fixed">
    <parent link="world"/>
    <child link="pedestal"/>
    <origin xyz="0 0 0.05"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 0 0.1" rpy="0.3 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.025" iyz="-0.002" izz="0.01"/>
    </inertial>
    <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="pedestal"/>
    <child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="2.5"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0 0.02 -0.05" rpy="0 0.7 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.012" ixy="0" ixz="0.0005" iyy="0.011" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 0.2" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.1" upper="0.4" effort="200" velocity="0.5"/>
    <dynamics damping="2.0"/>
  </joint>
  <link name="mid">
    <inertial>
      <origin xyz="0.03 0 0.01" rpy="0.1 0.2 0.3"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0025"/>
    </inertial>
  </link>
  <joint name="mid_joint" type="fixed">
    <parent link="l2"/>
    <child link="mid"/>
    <origin xyz="0.1 0.05 0" rpy="0.2 -0.4 0.7"/>
  </joint>
  <link name="sensor">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00015"/>
    </inertial>
  </link>
  <joint name="sensor_joint" type="fixed">
    <parent link="l2"/>
    <child link="sensor"/>
    <origin xyz="-0.02 0 0.04" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="l3"/>
  <joint name="j3" type="revolute">
    <parent link="mid"/>
    <child link="l3"/>
    <origin xyz="0.05 0 0.02" rpy="0 0 0.5235987755982988"/>
    <axis xyz="1 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="40" velocity="3"/>
  </joint>
  <link name="l3_shell">
    <inertial>
      <origin xyz="0.12 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="l3_shell_joint" type="fixed">
    <parent link="l3"/>
    <child link="l3_shell"/>
    <origin xyz="0 0 0" rpy="0 0 0.25"/>
  </joint>
  <link name="flap">
    <inertial>
      <origin xyz="0.01 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.00003"/>
    </inertial>
  </link>
  <joint name="flap_joint" type="revolute">
    <parent link="l3"/>
    <child link="flap"/>
    <origin xyz="0.1 0.03 0" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="0.1 0 0.01"/>
      <mass value="0.8"/>
      <inertia ixx="0.0005" ixy="0.00001" ixz="0" iyy="0.003" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="j4" type="continuous">
    <parent link="l3_shell"/>
    <child link="l4"/>
    <origin xyz="0.25 0 0" rpy="3.141592653589793 0 -1.5707963267948966"/>
    <axis xyz="0.6 0 0.8"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0.4"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="hand_joint" type="fixed">
    <parent link="l4"/>
    <child link="hand"/>
    <origin xyz="0.2 0 0.01" rpy="0 0.15 0"/>
  </joint>
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed">
    <parent link="hand"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.05" rpy="0 0 0.25"/>
  </joint>
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
  </transmission>
  <gazebo reference="l1"><material>Gazebo/Grey</material></gazebo>
</robot>
