<?xml version="1.0"?>
<!--
  Kinova Gen2 JACO2 j2n6s200: 6-DoF arm with a non-spherical (60 degree) wrist and the KG-2 two-finger hand.

  Written from Kinova's published kinematics (kinova-ros kinova_description, see
  shared/reference/kinova-gen2.md): joint names, origins, limits, velocities, efforts and link masses
  are Kinova's. Geometry is primitive (cylinders and boxes) in place of Kinova's meshes: dark grey
  links with lighter rings at the actuators. Inertias are those of the primitive solids with the
  published masses (Kinova publishes no full inertia tensors for every link).

  Frames: every arm joint rotates about its local z axis; joint angles equal the angles the arm's
  firmware reports (degrees * pi / 180, no offsets).

  End effector (j2n6s200_end_effector, fixed 0 0 -0.16 rpy pi 0 pi/2 from link 6, as Kinova's):
    +z  approach direction (points out of the palm, away from the wrist, along link 6's -z),
    +x  finger closing axis (finger 1 sits on the +x side, finger 2 on the -x side),
    +y  = z cross x, across the finger pads' width.
  Its origin is the grasp point: on the closing axis between the pads, 12 mm above their tips.

  HAND, PRISMATIC APPROXIMATION (documented simplification): the real KG-2 fingers are revolute
  (0 ... 1.51 rad, with under-actuated fingertips). Here each finger is a prismatic joint
  (j2n6s200_joint_finger_1/_2) moving straight towards the centre along the end-effector x axis,
  0 (open) ... 0.0425 m each, 85 mm total opening like the real hand. Each finger carries a box pad
  (0.012 thick along x, 0.020 wide along y, 0.045 long along z) reaching 12 mm beyond the
  end-effector point along the approach (near the fingertips, like Kinova's end-effector frame) and
  33 mm back towards the palm (robot/gripper_geometry.py holds these numbers for the planners), so the
  pads' inner faces meet at the end-effector point when both fingers are closed, and a
  slimmer proximal bar up to the palm set back 1 mm from the pad face so only the pads touch
  objects. Objects are held by friction only (no constraints): lateral friction 1.2 on the finger
  links (the twin may override it). A 2 mm gap separates the finger bars from the palm so the
  fingers never touch link 6; the two pads touch each other only at the fully closed limit.
-->
<robot name="j2n6s200">
  <material name="dark_grey"><color rgba="0.22 0.22 0.24 1"/></material>
  <material name="light_ring"><color rgba="0.72 0.72 0.74 1"/></material>
  <material name="finger_pad"><color rgba="0.12 0.12 0.12 1"/></material>

  <link name="j2n6s200_link_base">
    <inertial>
      <origin xyz="0 0 0.078375" rpy="0 0 0"/>
      <mass value="0.468"/>
      <inertia ixx="1.206e-03" ixy="0" ixz="0" iyy="1.206e-03" iyz="0" izz="4.951e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.068375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.046" length="0.13675"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.068375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.046" length="0.13675"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.14675" rpy="0 0 0"/>
      <geometry><cylinder radius="0.048" length="0.02"/></geometry>
      <material name="light_ring"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.14675" rpy="0 0 0"/>
      <geometry><cylinder radius="0.048" length="0.02"/></geometry>
    </collision>
  </link>

  <!-- Joint 1 (base yaw): continuous. -->
  <joint name="j2n6s200_joint_1" type="continuous">
    <parent link="j2n6s200_link_base"/>
    <child link="j2n6s200_link_1"/>
    <origin xyz="0 0 0.15675" rpy="0 3.1415926536 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" velocity="0.628"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="j2n6s200_link_1">
    <inertial>
      <origin xyz="0 0 -0.059375" rpy="0 0 0"/>
      <mass value="0.748"/>
      <inertia ixx="1.209e-03" ixy="0" ixz="0" iyy="1.209e-03" iyz="0" izz="6.597e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.059375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.11875"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.059375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.11875"/></geometry>
    </collision>
  </link>

  <!-- Joint 2 (shoulder): 47 ... 313 degrees. -->
  <joint name="j2n6s200_joint_2" type="revolute">
    <parent link="j2n6s200_link_1"/>
    <child link="j2n6s200_link_2"/>
    <origin xyz="0 0.0016 -0.11875" rpy="-1.5707963268 0 3.1415926536"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.8203047484" upper="5.4628805587" effort="80" velocity="0.628"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="j2n6s200_link_2">
    <inertial>
      <origin xyz="0 -0.205 0" rpy="1.5707963268 0 0"/>
      <mass value="0.99"/>
      <inertia ixx="1.426e-02" ixy="0" ixz="0" iyy="1.426e-02" iyz="0" izz="7.920e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.046" length="0.1"/></geometry>
      <material name="light_ring"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.046" length="0.1"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.205 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.038" length="0.32"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.205 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.038" length="0.32"/></geometry>
    </collision>
  </link>

  <!-- Joint 3 (elbow): 19 ... 341 degrees. -->
  <joint name="j2n6s200_joint_3" type="revolute">
    <parent link="j2n6s200_link_2"/>
    <child link="j2n6s200_link_3"/>
    <origin xyz="0 -0.41 0" rpy="0 3.1415926536 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.3316125579" upper="5.9515727493" effort="40" velocity="0.628"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="j2n6s200_link_3">
    <inertial>
      <origin xyz="0 0.10365 -0.0057" rpy="1.5707963268 0 0"/>
      <mass value="0.676"/>
      <inertia ixx="2.594e-03" ixy="0" ixz="0" iyy="2.594e-03" iyz="0" izz="3.461e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.09"/></geometry>
      <material name="light_ring"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.09"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.11365 -0.0114" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.032" length="0.1273"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.11365 -0.0114" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.032" length="0.1273"/></geometry>
    </collision>
  </link>

  <!-- Joint 4 (wrist 1): continuous. -->
  <joint name="j2n6s200_joint_4" type="continuous">
    <parent link="j2n6s200_link_3"/>
    <child link="j2n6s200_link_4"/>
    <origin xyz="0 0.2073 -0.0114" rpy="-1.5707963268 0 3.1415926536"/>
    <axis xyz="0 0 1"/>
    <limit effort="20" velocity="0.838"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="j2n6s200_link_4">
    <inertial>
      <origin xyz="0 -0.018515 -0.03207" rpy="2.617993878 0 0"/>
      <mass value="0.426"/>
      <inertia ixx="2.973e-04" ixy="0" ixz="0" iyy="2.973e-04" iyz="0" izz="2.047e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.036" length="0.035"/></geometry>
      <material name="light_ring"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.036" length="0.035"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.018515 -0.03207" rpy="2.617993878 0 0"/>
      <geometry><cylinder radius="0.03" length="0.0741"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.018515 -0.03207" rpy="2.617993878 0 0"/>
      <geometry><cylinder radius="0.03" length="0.0741"/></geometry>
    </collision>
  </link>

  <!-- Joint 5 (wrist 2): continuous. -->
  <joint name="j2n6s200_joint_5" type="continuous">
    <parent link="j2n6s200_link_4"/>
    <child link="j2n6s200_link_5"/>
    <origin xyz="0 -0.03703 -0.06414" rpy="1.0471975512 0 3.1415926536"/>
    <axis xyz="0 0 1"/>
    <limit effort="20" velocity="0.838"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="j2n6s200_link_5">
    <inertial>
      <origin xyz="0 -0.018515 -0.03207" rpy="2.617993878 0 0"/>
      <mass value="0.426"/>
      <inertia ixx="2.973e-04" ixy="0" ixz="0" iyy="2.973e-04" iyz="0" izz="2.047e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.036" length="0.035"/></geometry>
      <material name="light_ring"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.036" length="0.035"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.018515 -0.03207" rpy="2.617993878 0 0"/>
      <geometry><cylinder radius="0.03" length="0.0741"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.018515 -0.03207" rpy="2.617993878 0 0"/>
      <geometry><cylinder radius="0.03" length="0.0741"/></geometry>
    </collision>
  </link>

  <!-- Joint 6 (wrist 3): continuous. -->
  <joint name="j2n6s200_joint_6" type="continuous">
    <parent link="j2n6s200_link_5"/>
    <child link="j2n6s200_link_6"/>
    <origin xyz="0 -0.03703 -0.06414" rpy="1.0471975512 0 3.1415926536"/>
    <axis xyz="0 0 1"/>
    <limit effort="20" velocity="0.838"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="j2n6s200_link_6">
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="0.78"/>
      <inertia ixx="1.331e-03" ixy="0" ixz="0" iyy="1.331e-03" iyz="0" izz="7.897e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.036" length="0.03"/></geometry>
      <material name="light_ring"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.036" length="0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.115" rpy="0 0 0"/>
      <geometry><box size="0.05 0.118 0.01"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.115" rpy="0 0 0"/>
      <geometry><box size="0.05 0.118 0.01"/></geometry>
    </collision>
  </link>

  <!-- End effector = grasp point (midpoint of the finger pads); +z approach, +x closing axis. -->
  <joint name="j2n6s200_joint_end_effector" type="fixed">
    <parent link="j2n6s200_link_6"/>
    <child link="j2n6s200_end_effector"/>
    <origin xyz="0 0 -0.16" rpy="3.1415926536 0 1.5707963268"/>
  </joint>

  <link name="j2n6s200_end_effector">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1.000e-07" ixy="0" ixz="0" iyy="1.000e-07" iyz="0" izz="1.000e-07"/>
    </inertial>
  </link>

  <!-- Finger 1 (+x side): prismatic towards the centre, 0 open ... 0.0425 closed. -->
  <joint name="j2n6s200_joint_finger_1" type="prismatic">
    <parent link="j2n6s200_link_6"/>
    <child link="j2n6s200_link_finger_1"/>
    <origin xyz="0 0 -0.16" rpy="3.1415926536 0 1.5707963268"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.0425" effort="40" velocity="0.1"/>
  </joint>

  <link name="j2n6s200_link_finger_1">
    <inertial>
      <origin xyz="0.0485 0 -0.0105" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.021e-06" ixy="0" ixz="0" iyy="1.808e-06" iyz="0" izz="4.533e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.0485 0 -0.0105" rpy="0 0 0"/>
      <geometry><box size="0.012 0.02 0.045"/></geometry>
      <material name="finger_pad"/>
    </visual>
    <collision>
      <origin xyz="0.0485 0 -0.0105" rpy="0 0 0"/>
      <geometry><box size="0.012 0.02 0.045"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.049 0 -0.0355" rpy="0 0 0"/>
      <geometry><box size="0.011 0.02 0.005"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0.049 0 -0.0355" rpy="0 0 0"/>
      <geometry><box size="0.011 0.02 0.005"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.2"/>
    </contact>
  </link>

  <!-- Finger 2 (-x side): prismatic towards the centre, 0 open ... 0.0425 closed. -->
  <joint name="j2n6s200_joint_finger_2" type="prismatic">
    <parent link="j2n6s200_link_6"/>
    <child link="j2n6s200_link_finger_2"/>
    <origin xyz="0 0 -0.16" rpy="3.1415926536 0 1.5707963268"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.0425" effort="40" velocity="0.1"/>
  </joint>

  <link name="j2n6s200_link_finger_2">
    <inertial>
      <origin xyz="-0.0485 0 -0.0105" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.021e-06" ixy="0" ixz="0" iyy="1.808e-06" iyz="0" izz="4.533e-07"/>
    </inertial>
    <visual>
      <origin xyz="-0.0485 0 -0.0105" rpy="0 0 0"/>
      <geometry><box size="0.012 0.02 0.045"/></geometry>
      <material name="finger_pad"/>
    </visual>
    <collision>
      <origin xyz="-0.0485 0 -0.0105" rpy="0 0 0"/>
      <geometry><box size="0.012 0.02 0.045"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.049 0 -0.0355" rpy="0 0 0"/>
      <geometry><box size="0.011 0.02 0.005"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.049 0 -0.0355" rpy="0 0 0"/>
      <geometry><box size="0.011 0.02 0.005"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.2"/>
    </contact>
  </link>

</robot>
