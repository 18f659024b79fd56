<?xml version="1.0"?>
<!-- The hcp-bench planar hopper: Gym's Hopper geometry with randomised segment lengths.

     A fixed `world` link carries the planar freedom as prismatic x (`rootx`), prismatic z
     (`rootz`) and revolute pitch (`rooty`) joints, unactuated; `rootz` is the height of the
     torso's centre and `rooty` turns about world -y as in Gym. The actuated joints are
     `thigh_joint`, `leg_joint`, `foot_joint`. Every joint moves along or about its frame's z
     axis, so in the body's link frames x points forward, y up and z along world -y.

     Link masses follow Gym's (density 1000, m = rho pi r^2 (L + r)), times the mass scales
     m_torso, m_thigh, m_leg, m_foot; a_* are the armatures of the three actuated joints. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="$(arg name)">
  <xacro:arg name="gear_ratio" default="50"/>
  <xacro:include filename="parts.xacro"/>

  <xacro:arg name="name" default="hopper"/>
  <xacro:arg name="torso" default="0.40"/>
  <xacro:arg name="thigh" default="0.45"/>
  <xacro:arg name="leg" default="0.50"/>
  <xacro:arg name="foot" default="0.39"/>
  <xacro:arg name="m_torso" default="1"/>
  <xacro:arg name="m_thigh" default="1"/>
  <xacro:arg name="m_leg" default="1"/>
  <xacro:arg name="m_foot" default="1"/>
  <xacro:arg name="a_thigh" default="0"/>
  <xacro:arg name="a_leg" default="0"/>
  <xacro:arg name="a_foot" default="0"/>

  <xacro:property name="torso" value="$(arg torso)"/>
  <xacro:property name="thigh" value="$(arg thigh)"/>
  <xacro:property name="leg" value="$(arg leg)"/>
  <xacro:property name="foot" value="$(arg foot)"/>
  <xacro:property name="rho_pi" value="${1000 * pi}"/>
  <xacro:property name="rgba" value="0.7 0.5 0.3 1"/>

  <xacro:marker_link name="world"/>
  <xacro:marker_link name="slider_x"/>
  <xacro:marker_link name="slider_z"/>
  <joint name="rootx" type="prismatic">
    <parent link="world"/><child link="slider_x"/>
    <origin xyz="0 0 0" rpy="0 ${pi / 2} 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1000" upper="1000" effort="0" velocity="1000"/>
  </joint>
  <joint name="rootz" type="prismatic">
    <parent link="slider_x"/><child link="slider_z"/>
    <origin xyz="0 0 0" rpy="0 ${-pi / 2} 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1000" upper="1000" effort="0" velocity="1000"/>
  </joint>
  <!-- revolute with wide limits rather than continuous, so Pinocchio's q is the angle -->
  <joint name="rooty" type="revolute">
    <parent link="slider_z"/><child link="torso"/>
    <origin xyz="0 0 0" rpy="${pi / 2} 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1000" upper="1000" effort="0" velocity="1000"/>
  </joint>

  <link name="torso">
    <xacro:two_segment_inertial mass="${rho_pi * 0.05 ** 2 * (torso + 0.05) * $(arg m_torso)}"
        ax="0" ay="${-torso / 2}" az="0" aex="0" aey="1" aez="0" alen="${torso}" ar="0.05"/>
    <xacro:capsule_shape sx="0" sy="${-torso / 2}" sz="0" ex="0" ey="1" ez="0" length="${torso}" r="0.05" rgba="${rgba}"/>
  </link>

  <xacro:chain_joint name="thigh_joint" armature="$(arg a_thigh)" type="revolute" parent="torso" child="thigh"
      xyz="0 ${-torso / 2} 0" rpy="0 0 0" lower="${-150 * pi / 180}" upper="0" effort="200"/>
  <link name="thigh">
    <xacro:two_segment_inertial mass="${rho_pi * 0.05 ** 2 * (thigh + 0.05) * $(arg m_thigh)}"
        ax="0" ay="0" az="0" aex="0" aey="-1" aez="0" alen="${thigh}" ar="0.05"/>
    <xacro:capsule_shape sx="0" sy="0" sz="0" ex="0" ey="-1" ez="0" length="${thigh}" r="0.05" rgba="${rgba}"/>
  </link>

  <xacro:chain_joint name="leg_joint" armature="$(arg a_leg)" type="revolute" parent="thigh" child="leg"
      xyz="0 ${-thigh} 0" rpy="0 0 0" lower="${-150 * pi / 180}" upper="0" effort="200"/>
  <link name="leg">
    <xacro:two_segment_inertial mass="${rho_pi * 0.04 ** 2 * (leg + 0.04) * $(arg m_leg)}"
        ax="0" ay="0" az="0" aex="0" aey="-1" aez="0" alen="${leg}" ar="0.04"/>
    <xacro:capsule_shape sx="0" sy="0" sz="0" ex="0" ey="-1" ez="0" length="${leg}" r="0.04" rgba="${rgba}"/>
  </link>

  <!-- the foot reaches a third of its length behind the ankle, as Gym's (-0.13 .. 0.26) -->
  <xacro:chain_joint name="foot_joint" armature="$(arg a_foot)" type="revolute" parent="leg" child="foot"
      xyz="0 ${-leg} 0" rpy="0 0 0" lower="${-pi / 4}" upper="${pi / 4}" effort="200"/>
  <link name="foot">
    <xacro:two_segment_inertial mass="${rho_pi * 0.06 ** 2 * (foot + 0.06) * $(arg m_foot)}"
        ax="${-foot / 3}" ay="0" az="0" aex="1" aey="0" aez="0" alen="${foot}" ar="0.06"/>
    <xacro:capsule_shape sx="${-foot / 3}" sy="0" sz="0" ex="1" ey="0" ez="0" length="${foot}" r="0.06" rgba="${rgba}"/>
  </link>

  <xacro:marker_link name="poi"/>
  <xacro:fixed_joint name="poi_mount" parent="foot" child="poi" xyz="${foot / 6} 0 0"/>
</robot>
