<?xml version="1.0"?>
<!--
  3-DOF serial revolute arm: the first three joints of the UR5 (base, shoulder, elbow).
  Source of the numbers: Universal Robots' published UR5 parameters for kinematics and dynamics
  (standard DH: d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 m,
  alpha = (pi/2, 0, 0, pi/2, -pi/2, 0); link masses 3.7, 8.393, 2.275, 1.219, 1.219, 0.1879 kg; centres
  of mass in the DH frames (0,-0.02561,0.00193), (0.2125,0,0.11336), (0.15,0,0.0265), (0,-0.0018,0.01634),
  (0,0.0018,0.01634), (0,0,-0.001159) m) and the UR5 joint torque ratings (150 N m for the three large
  joints, 28 N m for the wrist).
  UR does not publish inertia tensors: every link's tensor is a solid-cylinder approximation
  (the same approach as the ROS ur_description package) with radius/length (m) of our choosing:
  (0.06,0.15,z), (0.054,0.425,x), (0.04,0.39225,x), (0.045,0.12,z), (0.045,0.12,z), (0.0375,0.0345,z),
  axis given in the DH frame. Friction is not published and is absent (zero).
  Frame convention: link i is the body after joint i; its inertial origin is the DH frame i
  (xyz = Tz(d_i) Tx(a_i), rpy = (alpha_i, 0, 0)); joint i+1 sits at that frame; axes are z; gravity -z.
  The wrist (links 4-6, 2.6259 kg in all) is lumped into one rigid body fixed to the forearm at
  the wrist-1 axis (a 0.3 m x 0.045 m cylinder centred 0.1 m along its z), merged by Pinocchio.
-->
<robot name="ur5_3dof">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530717959" upper="6.28318530717959" effort="150" velocity="3.14159265358979"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 -0.00193 0.063549" rpy="1.5707963267949 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0102675" ixy="0" ixz="0" iyy="0.0102675" iyz="0" izz="0.00666"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530717959" upper="6.28318530717959" effort="150" velocity="3.14159265358979"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.012236994" ixy="0" ixz="0" iyy="0.132450632416667" iyz="0" izz="0.132450632416667"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530717959" upper="6.28318530717959" effort="150" velocity="3.14159265358979"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="-0.24225 0 0.0265" rpy="0 0 0"/>
      <mass value="2.275"/>
      <inertia ixx="0.00182" ixy="0" ixz="0" iyy="0.030079303515625" iyz="0" izz="0.030079303515625"/>
    </inertial>
  </link>
  <joint name="wrist_mount" type="fixed">
    <parent link="link3"/>
    <child link="wrist_lumped"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
  </joint>
  <link name="wrist_lumped">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2.6259"/>
      <inertia ixx="0.021023611875" ixy="0" ixz="0" iyy="0.021023611875" iyz="0" izz="0.00265872375"/>
    </inertial>
  </link>
</robot>
