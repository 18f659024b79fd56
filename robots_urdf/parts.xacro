<?xml version="1.0"?>
<!-- Building blocks shared by the hcp-bench robot templates.

     Geometry is cylinders, spheres and boxes only, so that PyBullet and Pinocchio read the same
     text. A link's inertial is computed here from its segments (solid cylinders of uniform
     density) and its mass, so it follows the link lengths and the mass scale.

     PyBullet has no joint armature. An actuated joint with armature I_a gets a geared rotor:
     a small link on the joint's parent, turning about the same axis, with inertia I_a / N^2
     about that axis, that `hcp_bench.sim.load_robot` gears to the joint at N:1 (a JOINT_GEAR
     constraint). Reflected through the gear, the rotor resists the joint's acceleration with
     exactly I_a, and only the joint's own; joints nearer the base carry its I_a / N^2. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- A segment is a solid cylinder from point (sx, sy, sz) of the link frame along the unit
       axis (ex, ey, ez) for length len, with radius r. -->
  <xacro:macro name="segment_shape" params="sx sy sz ex ey ez length r rgba">
    <xacro:property name="rpy" value="${'%r %r 0' % (-pi / 2 * ey, pi / 2 * ex)}"/>
    <xacro:property name="xyz" value="${'%r %r %r' % (sx + ex * length / 2, sy + ey * length / 2, sz + ez * length / 2)}"/>
    <visual>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><cylinder radius="${r}" length="${length}"/></geometry>
      <material name="mat_${rgba.replace(' ', '_')}"><color rgba="${rgba}"/></material>
    </visual>
    <collision>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><cylinder radius="${r}" length="${length}"/></geometry>
    </collision>
  </xacro:macro>

  <!-- A capsule-like segment: the cylinder plus a sphere at each end in the collision shape
       (Pinocchio's URDF parser has no capsule). -->
  <xacro:macro name="capsule_shape" params="sx sy sz ex ey ez length r rgba">
    <xacro:segment_shape sx="${sx}" sy="${sy}" sz="${sz}" ex="${ex}" ey="${ey}" ez="${ez}"
        length="${length}" r="${r}" rgba="${rgba}"/>
    <xacro:end_sphere x="${sx}" y="${sy}" z="${sz}" r="${r}" rgba="${rgba}"/>
    <xacro:end_sphere x="${sx + ex * length}" y="${sy + ey * length}" z="${sz + ez * length}" r="${r}" rgba="${rgba}"/>
  </xacro:macro>

  <xacro:macro name="end_sphere" params="x y z r rgba">
    <visual>
      <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
      <geometry><sphere radius="${r}"/></geometry>
      <material name="mat_${rgba.replace(' ', '_')}"><color rgba="${rgba}"/></material>
    </visual>
    <collision>
      <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
      <geometry><sphere radius="${r}"/></geometry>
    </collision>
  </xacro:macro>

  <!-- Inertial of two segments a and b sharing the link's mass in proportion to their volume
       (give b a zero length for a link of one segment). -->
  <xacro:macro name="two_segment_inertial" params="mass
      ax ay az aex aey aez alen ar bx:=0 by:=0 bz:=0 bex:=0 bey:=0 bez:=1 blen:=0 br:=0.01">
    <xacro:property name="va" value="${pi * ar * ar * alen}"/>
    <xacro:property name="vb" value="${pi * br * br * blen}"/>
    <xacro:property name="ma" value="${mass * va / (va + vb)}"/>
    <xacro:property name="mb" value="${mass * vb / (va + vb)}"/>
    <!-- segment centres -->
    <xacro:property name="cax" value="${ax + aex * alen / 2}"/>
    <xacro:property name="cay" value="${ay + aey * alen / 2}"/>
    <xacro:property name="caz" value="${az + aez * alen / 2}"/>
    <xacro:property name="cbx" value="${bx + bex * blen / 2}"/>
    <xacro:property name="cby" value="${by + bey * blen / 2}"/>
    <xacro:property name="cbz" value="${bz + bez * blen / 2}"/>
    <!-- centre of mass -->
    <xacro:property name="cx" value="${(ma * cax + mb * cbx) / mass}"/>
    <xacro:property name="cy" value="${(ma * cay + mb * cby) / mass}"/>
    <xacro:property name="cz" value="${(ma * caz + mb * cbz) / mass}"/>
    <!-- each cylinder about its own centre: i_perp * E + (i_axis - i_perp) e e^T -->
    <xacro:property name="pa" value="${ma * (3 * ar * ar + alen * alen) / 12}"/>
    <xacro:property name="qa" value="${ma * ar * ar / 2 - pa}"/>
    <xacro:property name="pb" value="${mb * (3 * br * br + blen * blen) / 12}"/>
    <xacro:property name="qb" value="${mb * br * br / 2 - pb}"/>
    <!-- offsets of the segment centres from the centre of mass (parallel axis theorem) -->
    <xacro:property name="dax" value="${cax - cx}"/>
    <xacro:property name="day" value="${cay - cy}"/>
    <xacro:property name="daz" value="${caz - cz}"/>
    <xacro:property name="dbx" value="${cbx - cx}"/>
    <xacro:property name="dby" value="${cby - cy}"/>
    <xacro:property name="dbz" value="${cbz - cz}"/>
    <inertial>
      <origin xyz="${cx} ${cy} ${cz}" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia
        ixx="${pa + qa * aex * aex + pb + qb * bex * bex + ma * (day * day + daz * daz) + mb * (dby * dby + dbz * dbz)}"
        iyy="${pa + qa * aey * aey + pb + qb * bey * bey + ma * (dax * dax + daz * daz) + mb * (dbx * dbx + dbz * dbz)}"
        izz="${pa + qa * aez * aez + pb + qb * bez * bez + ma * (dax * dax + day * day) + mb * (dbx * dbx + dby * dby)}"
        ixy="${qa * aex * aey + qb * bex * bey - ma * dax * day - mb * dbx * dby}"
        ixz="${qa * aex * aez + qb * bex * bez - ma * dax * daz - mb * dbx * dbz}"
        iyz="${qa * aey * aez + qb * bey * bez - ma * day * daz - mb * dby * dbz}"/>
    </inertial>
  </xacro:macro>

  <!-- A joint of the chain: revolute about its frame's z axis, or fixed at angle 0 when the
       robot type removes it. -->
  <xacro:macro name="chain_joint" params="name type parent child xyz rpy lower upper effort armature:=0">
    <joint name="${name}" type="${type}">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <xacro:if value="${type != 'fixed'}">
        <axis xyz="0 0 1"/>
        <limit lower="${lower}" upper="${upper}" effort="${effort}" velocity="100"/>
      </xacro:if>
    </joint>
    <xacro:if value="${type != 'fixed' and float(armature) > 0}">
      <xacro:armature_rotor joint="${name}" parent="${parent}" xyz="${xyz}" rpy="${rpy}" armature="${armature}"/>
    </xacro:if>
  </xacro:macro>

  <!-- The geared rotor of joint `joint` (see the top of this file); `gear_ratio` is N. Its mass
       is negligible (1 g at the joint's centre); it has no collision shape. -->
  <xacro:property name="gear_ratio" value="$(arg gear_ratio)"/>
  <xacro:macro name="armature_rotor" params="joint parent xyz rpy armature">
    <xacro:property name="rotor_inertia" value="${float(armature) / float(gear_ratio) ** 2}"/>
    <joint name="${joint}_rotor" type="continuous">
      <parent link="${parent}"/>
      <child link="${joint}_rotor"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <axis xyz="0 0 1"/>
    </joint>
    <link name="${joint}_rotor">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="0.001"/>
        <inertia ixx="${rotor_inertia / 2}" iyy="${rotor_inertia / 2}" izz="${rotor_inertia}" ixy="0" ixz="0" iyz="0"/>
      </inertial>
    </link>
  </xacro:macro>

  <xacro:macro name="fixed_joint" params="name parent child xyz rpy:='0 0 0'">
    <joint name="${name}" type="fixed">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
    </joint>
  </xacro:macro>

  <!-- A massless marker link (the point of interest). -->
  <xacro:macro name="marker_link" params="name">
    <link name="${name}">
      <inertial>
        <mass value="0"/>
        <inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>
      </inertial>
    </link>
  </xacro:macro>

  <xacro:macro name="box_link" params="name mass sx sy sz x:=0 y:=0 z:=0 rgba:='0.2 0.2 0.2 1'">
    <link name="${name}">
      <inertial>
        <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="${mass * (sy * sy + sz * sz) / 12}" iyy="${mass * (sx * sx + sz * sz) / 12}"
                 izz="${mass * (sx * sx + sy * sy) / 12}" ixy="0" ixz="0" iyz="0"/>
      </inertial>
      <visual>
        <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
        <geometry><box size="${sx} ${sy} ${sz}"/></geometry>
        <material name="mat_${rgba.replace(' ', '_')}"><color rgba="${rgba}"/></material>
      </visual>
      <collision>
        <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
        <geometry><box size="${sx} ${sy} ${sz}"/></geometry>
      </collision>
    </link>
  </xacro:macro>
</robot>
