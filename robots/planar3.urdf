<?xml version="1.0"?>
<!-- The report's 3-DOF planar arm (robots/planar3.yaml) as a URDF whose dynamics equal the planar model's.

     Planar model: joints turn about +z of the plane, angles counter-clockwise from +x, links along x,
     gravity along -y. URDF's gravity acts along -z, so the arm lies in URDF's x-z plane: planar x is
     URDF x, planar y is URDF z, and the planar rotation axis +z = x cross y becomes x cross z = -y:
     every joint has axis "0 -1 0" (a positive angle turns +x towards +z, as the planar angle turns
     +x towards +y). The joints are continuous: the planar model has no joint limits (URDF requires a
     <limit> on a revolute joint; load_urdf reads continuous as revolute).

     The planar model's tip is the end of link 3: load it with tip="tcp" (a link fixed at l_3 along x of
     link 3), so that the tool frame is there; without tip the tool frame is link 3's joint frame.

     Values: the YAML's ratios cannot be written in URDF. length 1/3, com 1/6 and inertia 1/36 are
     written as the nearest doubles to 17 significant digits (0.33333333333333331, 0.16666666666666666,
     0.027777777777777776); mass 3, damping 1.0 (and gravity 9.81, load_urdf's default) are the YAML's own decimals.

     Inertia: iyy is the YAML's inertia (about the rotation axis, through the com). ixx and izz do not
     affect planar motion (the arm never turns about x or z); they are set equal to iyy so that the
     tensor is a valid one (positive semi-definite, triangle inequalities). -->
<robot name="arm3">
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <dynamics damping="1.0" friction="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.16666666666666666 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.027777777777777776" ixy="0" ixz="0" iyy="0.027777777777777776" iyz="0" izz="0.027777777777777776"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.33333333333333331 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <dynamics damping="1.0" friction="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.16666666666666666 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.027777777777777776" ixy="0" ixz="0" iyy="0.027777777777777776" iyz="0" izz="0.027777777777777776"/>
    </inertial>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.33333333333333331 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <dynamics damping="1.0" friction="0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.16666666666666666 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.027777777777777776" ixy="0" ixz="0" iyy="0.027777777777777776" iyz="0" izz="0.027777777777777776"/>
    </inertial>
  </link>
  <!-- The tool centre point: the end of link 3, where the planar model's tip is. -->
  <joint name="tcp_joint" type="fixed">
    <parent link="link3"/>
    <child link="tcp"/>
    <origin xyz="0.33333333333333331 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tcp"/>
</robot>
