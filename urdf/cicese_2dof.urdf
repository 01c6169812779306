<?xml version="1.0"?>
<!--
  CICESE 2-DOF vertical direct-drive arm: the arm of Pizarro-Lerma et al., Mathematics 2025, 13, 977
  (Table 1), with the corrected lc2 = 0.048 m (the printed 0.091 m contradicts every lc2-dependent
  coefficient of the authors' own simulation model, see shared/notes/paper-notes.md section 1).

  Frames: both joint axes are horizontal (y), gravity is -z, q = 0 is the arm hanging straight down.
  Table 1: l1 = l2 = 0.45 m, lc1 = 0.091 m, lc2 = 0.048 m, m1 = 23.902 kg, m2 = 3.880 kg,
           I1 = 1.266 kg m^2, I2 = 0.093 kg m^2 (about the centre of mass, around the joint axis),
           f_v1 = 2.288, f_v2 = 0.175 N m s/rad (viscous, <dynamics damping>).
  Coulomb friction (<dynamics friction>): 7.17 N m on joint 1, 1.734 N m on joint 2. The authors'
  model is asymmetric on joint 1 (+7.17 N m for dq1 > 0, -8.049 N m for dq1 < 0); a URDF holds one
  value, so the asymmetry is given in the scenario file (sim/paper_cicese.toml, [plant.coulomb]).
  Actuator limits (<limit effort>): 150 N m and 15 N m.
  Not published: the inertia about the two axes normal to y (set equal to the axial value so the
  tensor is physically valid; no analysis uses it) and the velocity limits (velocity="0", the
  URDF specification requires the attribute: read as "not given" and warned about when this file is
  used alone; the bundled scenarios sim/paper_cicese*.toml state them as not known with
  [robot.joints.NAME] velocity = "none", so no check of the trajectory against a made-up limit).
  Both joints are continuous: the paper's trajectory takes q2 beyond pi.
-->
<robot name="cicese_2dof">
  <link name="base_link"/>

  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="150" velocity="0"/>
    <dynamics damping="2.288" friction="7.17"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.091" rpy="0 0 0"/>
      <mass value="23.902"/>
      <inertia ixx="1.266" ixy="0" ixz="0" iyy="1.266" iyz="0" izz="1.266"/>
    </inertial>
  </link>

  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="15" velocity="0"/>
    <dynamics damping="0.175" friction="1.734"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 -0.048" rpy="0 0 0"/>
      <mass value="3.88"/>
      <inertia ixx="0.093" ixy="0" ixz="0" iyy="0.093" iyz="0" izz="0.093"/>
    </inertial>
  </link>
</robot>
