<?xml version="1.0"?>
<!-- Building blocks shared by the hcp-bench robot templates.

     Geometry is cylinders, spheres and boxes only, so that PyBullet and Pinocchio read the same
     text. A link's inertial is computed here from its segments (solid cylinders of uniform
     density) and its mass, so it follows the link lengths and the mass scale; an armature
     is added as a massless thin disc (I_a/2, I_a/2, I_a) about the link frame's z axis, which is
     the joint axis of every actuated joint. -->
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
       (give b a zero length for a link of one segment), plus the armature disc. -->
  <xacro:macro name="two_segment_inertial" params="mass armature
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
        ixx="${pa + qa * aex * aex + pb + qb * bex * bex + ma * (day * day + daz * daz) + mb * (dby * dby + dbz * dbz) + armature / 2}"
        iyy="${pa + qa * aey * aey + pb + qb * bey * bey + ma * (dax * dax + daz * daz) + mb * (dbx * dbx + dbz * dbz) + armature / 2}"
        izz="${pa + qa * aez * aez + pb + qb * bez * bez + ma * (dax * dax + day * day) + mb * (dbx * dbx + dby * dby) + armature}"
        ixy="${qa * aex * aey + qb * bex * bey - ma * dax * day - mb * dbx * dby}"
        ixz="${qa * aex * aez + qb * bex * bez - ma * dax * daz - mb * dbx * dbz}"
        iyz="${qa * aey * aez + qb * bey * bez - ma * day * daz - mb * dby * dbz}"/>
    </inertial>
  </xacro:macro>

  <!-- A joint of the chain: revolute about its frame's z axis, or fixed at angle 0 when the
       robot type removes it. -->
  <xacro:macro name="chain_joint" params="name type parent child xyz rpy lower upper effort">
    <joint name="${name}" type="${type}">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <xacro:if value="${type != 'fixed'}">
        <axis xyz="0 0 1"/>
        <limit lower="${lower}" upper="${upper}" effort="${effort}" velocity="100"/>
      </xacro:if>
    </joint>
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
