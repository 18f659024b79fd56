<?xml version="1.0"?>
<!-- The hcp-bench manipulator family (reference section 1).

     arm:=sawyer      the simplified Sawyer-like chain j0..j6 with randomised link lengths;
                      collapsed:=true gives type J (collinear offsets removed).
     arm:=fetch_like  a Fetch-like 7-DOF arm with nominal dimensions.
     tool:=gripper    point of interest `poi` at the gripper's reference point;
     tool:=peg        a 0.16 m peg fixed in the gripper, `poi` at the peg's bottom.

     Each j*_type is `revolute` or `fixed` (a removed joint, fixed at angle 0). Every revolute
     joint turns about its frame's z axis. m* scale the mass (and inertia) of link l*, a* are
     the armatures (kg m^2), each given to a geared rotor (see parts.xacro). -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="$(arg name)">
  <xacro:arg name="gear_ratio" default="50"/>
  <xacro:include filename="parts.xacro"/>

  <xacro:arg name="name" default="robot"/>
  <xacro:arg name="arm" default="sawyer"/>
  <xacro:arg name="tool" default="gripper"/>
  <xacro:arg name="collapsed" default="false"/>
  <xacro:arg name="j0_type" default="revolute"/>
  <xacro:arg name="j1_type" default="revolute"/>
  <xacro:arg name="j2_type" default="revolute"/>
  <xacro:arg name="j3_type" default="revolute"/>
  <xacro:arg name="j4_type" default="revolute"/>
  <xacro:arg name="j5_type" default="revolute"/>
  <xacro:arg name="j6_type" default="revolute"/>
  <!-- link segment lengths (m); the nominal values reproduce the reference table -->
  <xacro:arg name="l0" default="0.290"/>
  <xacro:arg name="l1_1" default="0.119"/>
  <xacro:arg name="l1_2" default="0.140"/>
  <xacro:arg name="l2" default="0.263"/>
  <xacro:arg name="l3_1" default="0.120"/>
  <xacro:arg name="l3_2" default="0.127"/>
  <xacro:arg name="l4" default="0.275"/>
  <xacro:arg name="l5_1" default="0.096"/>
  <xacro:arg name="l5_2" default="0.076"/>
  <xacro:arg name="l6" default="0.049"/>
  <xacro:arg name="m0" default="1"/>
  <xacro:arg name="m1" default="1"/>
  <xacro:arg name="m2" default="1"/>
  <xacro:arg name="m3" default="1"/>
  <xacro:arg name="m4" default="1"/>
  <xacro:arg name="m5" default="1"/>
  <xacro:arg name="m6" default="1"/>
  <xacro:arg name="a0" default="0"/>
  <xacro:arg name="a1" default="0"/>
  <xacro:arg name="a2" default="0"/>
  <xacro:arg name="a3" default="0"/>
  <xacro:arg name="a4" default="0"/>
  <xacro:arg name="a5" default="0"/>
  <xacro:arg name="a6" default="0"/>

  <xacro:property name="arm_rgba" value="0.5 0.1 0.1 1"/>
  <xacro:property name="wrist_rgba" value="0.1 0.1 0.1 1"/>

  <link name="base">
    <xacro:two_segment_inertial mass="2.0687"
        ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="0.08" ar="0.068"/>
    <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="0.08" r="0.068" rgba="${arm_rgba}"/>
  </link>

  <!-- ====================================================== Sawyer-like chain -->
  <xacro:if value="${'$(arg arm)' == 'sawyer'}">
    <xacro:property name="l0" value="$(arg l0)"/>
    <xacro:property name="l1_1" value="$(arg l1_1)"/>
    <xacro:property name="l1_2" value="$(arg l1_2)"/>
    <xacro:property name="l2" value="$(arg l2)"/>
    <xacro:property name="l3_1" value="$(arg l3_1)"/>
    <xacro:property name="l3_2" value="$(arg l3_2)"/>
    <xacro:property name="l4" value="$(arg l4)"/>
    <xacro:property name="l5_1" value="$(arg l5_1)"/>
    <xacro:property name="l5_2" value="$(arg l5_2)"/>
    <xacro:property name="l6" value="$(arg l6)"/>
    <xacro:property name="collapsed" value="${'$(arg collapsed)' == 'true'}"/>
    <!-- A segment's change from nominal moves the next joint by the same amount along the
         segment; type J drops the offsets that are collinear with the next joint axis. -->
    <xacro:property name="j1_y" value="${0 if collapsed else 0.05}"/>
    <xacro:property name="j2_z" value="${0 if collapsed else 0.1336 + l1_1 - 0.119}"/>
    <xacro:property name="j3_y" value="${0 if collapsed else -0.042}"/>
    <xacro:property name="j4_z" value="${0 if collapsed else -(0.1265 + l3_1 - 0.120)}"/>
    <xacro:property name="j5_y" value="${0 if collapsed else 0.040}"/>
    <xacro:property name="j6_z" value="${0 if collapsed else 0.0958 + l5_1 - 0.096}"/>
    <!-- type J keeps a short stub (length l*_1) centred on the joint -->
    <xacro:property name="s1" value="${-l1_1 / 2 if collapsed else 0}"/>
    <xacro:property name="s3" value="${l3_1 / 2 if collapsed else 0}"/>
    <xacro:property name="s5" value="${-l5_1 / 2 if collapsed else 0}"/>

    <xacro:chain_joint name="j0" armature="$(arg a0)" type="$(arg j0_type)" parent="base" child="l0"
        xyz="0 0 0.08" rpy="0 0 0" lower="-3.0503" upper="3.0503" effort="80"/>
    <link name="l0">
      <xacro:two_segment_inertial mass="${5.3213 * $(arg m0)}"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="${l0}" ar="0.068"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="${l0}" r="0.068" rgba="${arm_rgba}"/>
    </link>

    <xacro:chain_joint name="j1" armature="$(arg a1)" type="$(arg j1_type)" parent="l0" child="l1"
        xyz="0.081 ${j1_y} ${0.237 + l0 - 0.290}" rpy="${-pi / 2} ${pi / 2} 0"
        lower="-3.8095" upper="2.2736" effort="80"/>
    <link name="l1">
      <xacro:two_segment_inertial mass="${4.505 * $(arg m1)}"
          ax="0" ay="0" az="${s1}" aex="0" aey="0" aez="1" alen="${l1_1}" ar="0.068"
          bx="0" by="0" bz="${j2_z}" bex="0" bey="-1" bez="0" blen="${l1_2}" br="0.053"/>
      <xacro:segment_shape sx="0" sy="0" sz="${s1}" ex="0" ey="0" ez="1" length="${l1_1}" r="0.068" rgba="${arm_rgba}"/>
      <xacro:segment_shape sx="0" sy="0" sz="${j2_z}" ex="0" ey="-1" ez="0" length="${l1_2}" r="0.053" rgba="${arm_rgba}"/>
    </link>

    <xacro:chain_joint name="j2" armature="$(arg a2)" type="$(arg j2_type)" parent="l1" child="l2"
        xyz="0 ${-(0.140 + l1_2 - 0.140)} ${j2_z}" rpy="${pi / 2} 0 0"
        lower="-3.0426" upper="3.0426" effort="40"/>
    <link name="l2">
      <xacro:two_segment_inertial mass="${1.745 * $(arg m2)}"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="${l2}" ar="0.053"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="${l2}" r="0.053" rgba="${arm_rgba}"/>
    </link>

    <xacro:chain_joint name="j3" armature="$(arg a3)" type="$(arg j3_type)" parent="l2" child="l3"
        xyz="0 ${j3_y} ${0.263 + l2 - 0.263}" rpy="${-pi / 2} 0 0"
        lower="-3.0439" upper="3.0439" effort="40"/>
    <link name="l3">
      <xacro:two_segment_inertial mass="${2.5097 * $(arg m3)}"
          ax="0" ay="0" az="${s3}" aex="0" aey="0" aez="-1" alen="${l3_1}" ar="0.052"
          bx="0" by="0" bz="${j4_z}" bex="0" bey="-1" bez="0" blen="${l3_2}" br="0.045"/>
      <xacro:segment_shape sx="0" sy="0" sz="${s3}" ex="0" ey="0" ez="-1" length="${l3_1}" r="0.052" rgba="${arm_rgba}"/>
      <xacro:segment_shape sx="0" sy="0" sz="${j4_z}" ex="0" ey="-1" ez="0" length="${l3_2}" r="0.045" rgba="${arm_rgba}"/>
    </link>

    <xacro:chain_joint name="j4" armature="$(arg a4)" type="$(arg j4_type)" parent="l3" child="l4"
        xyz="0 ${-(0.1265 + l3_2 - 0.127)} ${j4_z}" rpy="${pi / 2} 0 0"
        lower="-2.9761" upper="2.9761" effort="9"/>
    <link name="l4">
      <xacro:two_segment_inertial mass="${1.1136 * $(arg m4)}"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="${l4}" ar="0.045"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="${l4}" r="0.045" rgba="${arm_rgba}"/>
    </link>

    <xacro:chain_joint name="j5" armature="$(arg a5)" type="$(arg j5_type)" parent="l4" child="l5"
        xyz="0 ${j5_y} ${0.275 + l4 - 0.275}" rpy="${-pi / 2} 0 0"
        lower="-2.9761" upper="2.9761" effort="9"/>
    <link name="l5">
      <xacro:two_segment_inertial mass="${1.5625 * $(arg m5)}"
          ax="0" ay="0" az="${s5}" aex="0" aey="0" aez="1" alen="${l5_1}" ar="0.042"
          bx="0" by="0" bz="${j6_z}" bex="0" bey="-1" bez="0" blen="${l5_2}" br="0.041"/>
      <xacro:segment_shape sx="0" sy="0" sz="${s5}" ex="0" ey="0" ez="1" length="${l5_1}" r="0.042" rgba="${arm_rgba}"/>
      <xacro:segment_shape sx="0" sy="0" sz="${j6_z}" ex="0" ey="-1" ez="0" length="${l5_2}" r="0.041" rgba="${arm_rgba}"/>
    </link>

    <xacro:chain_joint name="j6" armature="$(arg a6)" type="$(arg j6_type)" parent="l5" child="l6"
        xyz="0 ${-(0.076 + l5_2 - 0.076)} ${j6_z}" rpy="${-pi / 2} 0 ${-pi}"
        lower="-4.7124" upper="4.7124" effort="9"/>
    <link name="l6">
      <xacro:two_segment_inertial mass="${0.3292 * $(arg m6)}"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="${l6}" ar="0.041"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="${l6}" r="0.041" rgba="${wrist_rgba}"/>
    </link>
    <!-- connector plate (0.0151 m) between l6 and the gripper base -->
    <xacro:fixed_joint name="tool_mount" parent="l6" child="gripper" xyz="0 0 ${0.0488 + l6 - 0.049 + 0.0151}"/>
  </xacro:if>

  <!-- ====================================================== Fetch-like chain -->
  <!-- Joint offsets are the Fetch arm's (x forward, every frame aligned with the base at
       q = 0), re-expressed in frames whose z is the joint axis: rpy (-pi/2, 0, 0) turns z onto
       y, (0, pi/2, 0) onto x. -->
  <xacro:if value="${'$(arg arm)' == 'fetch_like'}">
    <xacro:property name="q" value="${pi / 2}"/>
    <!-- the column that carries the shoulder 0.26 m above the base (fixed to the base) -->
    <link name="pedestal">
      <xacro:two_segment_inertial mass="5.0"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="0.18" ar="0.06"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="0.18" r="0.06" rgba="${arm_rgba}"/>
    </link>
    <xacro:fixed_joint name="pedestal_mount" parent="base" child="pedestal" xyz="0 0 0.08"/>
    <xacro:chain_joint name="j0" armature="$(arg a0)" type="$(arg j0_type)" parent="base" child="l0"
        xyz="0 0 0.26" rpy="0 0 0" lower="-1.6056" upper="1.6056" effort="33.82"/>
    <link name="l0">
      <xacro:two_segment_inertial mass="${2.5587 * $(arg m0)}"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="0.06" ar="0.06"
          bx="0" by="0" bz="0.06" bex="1" bey="0" bez="0" blen="0.117" br="0.06"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="0.06" r="0.06" rgba="${arm_rgba}"/>
      <xacro:segment_shape sx="0" sy="0" sz="0.06" ex="1" ey="0" ez="0" length="0.117" r="0.06" rgba="${arm_rgba}"/>
    </link>
    <!-- shoulder lift, axis y -->
    <xacro:chain_joint name="j1" armature="$(arg a1)" type="$(arg j1_type)" parent="l0" child="l1"
        xyz="0.117 0 0.06" rpy="${-q} 0 0" lower="-1.221" upper="1.518" effort="131.76"/>
    <link name="l1">
      <xacro:two_segment_inertial mass="${2.6615 * $(arg m1)}"
          ax="0" ay="0" az="0" aex="1" aey="0" aez="0" alen="0.219" ar="0.055"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="1" ey="0" ez="0" length="0.219" r="0.055" rgba="${arm_rgba}"/>
    </link>
    <!-- upper-arm roll, axis x -->
    <xacro:chain_joint name="j2" armature="$(arg a2)" type="$(arg j2_type)" parent="l1" child="l2"
        xyz="0.219 0 0" rpy="${q} 0 ${q}" lower="${-pi}" upper="${pi}" effort="76.94"/>
    <link name="l2">
      <xacro:two_segment_inertial mass="${2.3311 * $(arg m2)}"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="0.133" ar="0.05"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="0.133" r="0.05" rgba="${arm_rgba}"/>
    </link>
    <!-- elbow flex, axis y -->
    <xacro:chain_joint name="j3" armature="$(arg a3)" type="$(arg j3_type)" parent="l2" child="l3"
        xyz="0 0 0.133" rpy="${-q} ${-q} 0" lower="-2.251" upper="2.251" effort="66.18"/>
    <link name="l3">
      <xacro:two_segment_inertial mass="${2.1299 * $(arg m3)}"
          ax="0" ay="0" az="0" aex="1" aey="0" aez="0" alen="0.197" ar="0.05"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="1" ey="0" ez="0" length="0.197" r="0.05" rgba="${arm_rgba}"/>
    </link>
    <!-- forearm roll, axis x -->
    <xacro:chain_joint name="j4" armature="$(arg a4)" type="$(arg j4_type)" parent="l3" child="l4"
        xyz="0.197 0 0" rpy="${q} 0 ${q}" lower="${-pi}" upper="${pi}" effort="29.35"/>
    <link name="l4">
      <xacro:two_segment_inertial mass="${1.6563 * $(arg m4)}"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="0.1245" ar="0.045"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="0.1245" r="0.045" rgba="${arm_rgba}"/>
    </link>
    <!-- wrist flex, axis y -->
    <xacro:chain_joint name="j5" armature="$(arg a5)" type="$(arg j5_type)" parent="l4" child="l5"
        xyz="0 0 0.1245" rpy="${-q} ${-q} 0" lower="-2.16" upper="2.16" effort="25.7"/>
    <link name="l5">
      <xacro:two_segment_inertial mass="${1.725 * $(arg m5)}"
          ax="0" ay="0" az="0" aex="1" aey="0" aez="0" alen="0.1385" ar="0.045"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="1" ey="0" ez="0" length="0.1385" r="0.045" rgba="${arm_rgba}"/>
    </link>
    <!-- wrist roll, axis x -->
    <xacro:chain_joint name="j6" armature="$(arg a6)" type="$(arg j6_type)" parent="l5" child="l6"
        xyz="0.1385 0 0" rpy="${q} 0 ${q}" lower="${-pi}" upper="${pi}" effort="7.36"/>
    <link name="l6">
      <xacro:two_segment_inertial mass="${0.1354 * $(arg m6)}"
          ax="0" ay="0" az="0" aex="0" aey="0" aez="1" alen="0.0954" ar="0.04"/>
      <xacro:segment_shape sx="0" sy="0" sz="0" ex="0" ey="0" ez="1" length="0.0954" r="0.04" rgba="${wrist_rgba}"/>
    </link>
    <!-- the gripper base sits so that its reference point is the Fetch gripper point -->
    <xacro:fixed_joint name="tool_mount" parent="l6" child="gripper" xyz="-0.003 0 ${0.166 - 0.05552}"/>
  </xacro:if>

  <!-- ====================================================== tool -->
  <!-- Gripper base with two fingers fixed open (the tasks need no grasp). Its frame's z points
       away from the wrist. -->
  <xacro:box_link name="gripper" mass="0.5209" sx="0.04" sy="0.1" sz="0.05" z="0.025" rgba="${wrist_rgba}"/>
  <!-- the connector plate between the wrist and the gripper base (its mass is in the gripper's) -->
  <link name="connector_plate">
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.00755" rpy="0 0 0"/>
      <geometry><cylinder radius="0.041" length="0.0151"/></geometry>
      <material name="mat_plate"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
  </link>
  <xacro:fixed_joint name="connector_plate_mount" parent="gripper" child="connector_plate" xyz="0 0 0"/>
  <xacro:box_link name="finger_left" mass="0.03" sx="0.01" sy="0.0135" sz="0.075" z="0.0375"/>
  <xacro:box_link name="finger_right" mass="0.03" sx="0.01" sy="0.0135" sz="0.075" z="0.0375"/>
  <xacro:fixed_joint name="finger_left_mount" parent="gripper" child="finger_left" xyz="0.003 0.03 0.05"/>
  <xacro:fixed_joint name="finger_right_mount" parent="gripper" child="finger_right" xyz="0.003 -0.03 0.05"/>

  <xacro:marker_link name="poi"/>
  <xacro:if value="${'$(arg tool)' == 'gripper'}">
    <xacro:fixed_joint name="poi_mount" parent="gripper" child="poi" xyz="0.003 0 0.05552"/>
  </xacro:if>
  <xacro:if value="${'$(arg tool)' == 'peg'}">
    <!-- the peg (r 0.012 m, 0.16 m, 0.01 kg) is held across the gripper; at q = 0 it hangs
         straight down and `poi` is its bottom end -->
    <link name="peg">
      <xacro:two_segment_inertial mass="0.01"
          ax="0" ay="0" az="-0.08" aex="0" aey="0" aez="1" alen="0.16" ar="0.012"/>
      <xacro:segment_shape sx="0" sy="0" sz="-0.08" ex="0" ey="0" ez="1" length="0.16" r="0.012" rgba="0.2 0.6 0.99 1"/>
    </link>
    <xacro:fixed_joint name="peg_mount" parent="gripper" child="peg" xyz="-0.04 0 0.1" rpy="0 ${pi / 2} 0"/>
    <xacro:fixed_joint name="poi_mount" parent="peg" child="poi" xyz="0 0 -0.08"/>
  </xacro:if>
</robot>
