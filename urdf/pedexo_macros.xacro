<?xml version="1.0"?>
<!--
  Macros of the pedexo URDF. Every number comes from config/child.yaml or
  config/exoskeleton.yaml (sources cited there); pedexo.child and pedexo.exoskeleton compute the
  same quantities in Python from the same files.
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="cfg" value="${xacro.load_yaml('config/child.yaml')}"/>
  <xacro:property name="exo_cfg" value="${xacro.load_yaml('config/exoskeleton.yaml')}"/>

  <!-- The child: measured height and mass, or Table 1 interpolated linearly in age. -->
  <xacro:property name="census" value="${cfg['census']}"/>
  <xacro:property name="age" value="${float(xacro.arg('age'))}"/>
  <xacro:property name="_i" value="${0 if age &lt;= census['ages'][1] else 1}"/>
  <xacro:property name="_w" value="${(age - census['ages'][_i]) / (census['ages'][_i + 1] - census['ages'][_i])}"/>
  <xacro:property name="measured" value="${xacro.arg('height') != ''}"/>
  <xacro:property name="height" value="${float(xacro.arg('height')) if measured else census['height'][_i] + (census['height'][_i + 1] - census['height'][_i]) * _w}"/>
  <xacro:property name="body_mass" value="${float(xacro.arg('mass')) if measured else census['mass'][_i] + (census['mass'][_i + 1] - census['mass'][_i]) * _w}"/>

  <!-- Segment lengths: measured where given, else Winter's fractions of the height. -->
  <xacro:property name="seg" value="${cfg['segments']}"/>
  <xacro:property name="hat_length" value="${seg['hat']['length_fraction'] * height}"/>
  <xacro:property name="thigh_length_child" value="${float(xacro.arg('child_thigh_length')) if xacro.arg('child_thigh_length') != '' else seg['thigh']['length_fraction'] * height}"/>
  <xacro:property name="shank_length_child" value="${float(xacro.arg('child_shank_length')) if xacro.arg('child_shank_length') != '' else seg['shank']['length_fraction'] * height}"/>
  <xacro:property name="hip_width_child" value="${float(xacro.arg('child_hip_width')) if xacro.arg('child_hip_width') != '' else cfg['hip_width_fraction'] * height}"/>

  <!-- Frame settings: explicit, or the child's own dimensions (hip width at least the frame's minimum). -->
  <xacro:property name="adj" value="${exo_cfg['adjustability']}"/>
  <xacro:property name="hip_width" value="${float(xacro.arg('hip_width')) if xacro.arg('hip_width') != '' else max(hip_width_child, adj['hip_width'][0])}"/>
  <xacro:property name="frame_thigh_length" value="${float(xacro.arg('thigh_length')) if xacro.arg('thigh_length') != '' else thigh_length_child}"/>
  <xacro:property name="with_exo" value="${xacro.arg('exo') in ('true', 'True', '1')}"/>
  <xacro:property name="act" value="${exo_cfg['actuator']}"/>
  <xacro:property name="rom" value="${exo_cfg['range_of_motion']}"/>

  <!-- Looks: the child semi-transparent, the exoskeleton metallic. -->
  <xacro:macro name="skin">
    <material name="skin"><color rgba="0.96 0.78 0.66 0.45"/></material>
  </xacro:macro>
  <xacro:macro name="aluminium">
    <material name="aluminium"><color rgba="0.72 0.74 0.78 1.0"/></material>
  </xacro:macro>
  <xacro:macro name="actuator_black">
    <material name="actuator"><color rgba="0.15 0.15 0.17 1.0"/></material>
  </xacro:macro>

  <!-- Inertial of a body whose CoM lies on the link's z axis at z [m]; iyy [kg m2] is the
       sagittal inertia about the CoM. ixx = iyy and izz = iyy / 10 (a slender segment) keep the
       tensor physically valid; the planar model uses iyy only. -->
  <xacro:macro name="axial_inertial" params="mass z iyy">
    <inertial>
      <origin xyz="0 0 ${z}" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${iyy}" ixy="0" ixz="0" iyy="${iyy}" iyz="0" izz="${iyy / 10}"/>
    </inertial>
  </xacro:macro>

  <!-- A child segment from Winter's fractions: mass, CoM along -z (or +z for the HAT), inertia. -->
  <xacro:macro name="segment_inertial" params="name length direction">
    <xacro:property name="m" value="${seg[name]['mass_fraction'] * body_mass}"/>
    <xacro:property name="rg" value="${seg[name]['gyration_fraction'] * length}"/>
    <xacro:axial_inertial mass="${m}" z="${direction * seg[name]['com_fraction'] * length}" iyy="${m * rg * rg}"/>
  </xacro:macro>

  <xacro:macro name="fixed_part" params="name parent">
    <joint name="${name}_joint" type="fixed">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <parent link="${parent}"/>
      <child link="${name}"/>
    </joint>
  </xacro:macro>

  <xacro:macro name="sagittal_joint" params="name parent child y z lower upper">
    <joint name="${name}" type="revolute">
      <origin xyz="0 ${y} ${z}" rpy="0 0 0"/>
      <parent link="${parent}"/>
      <child link="${child}"/>
      <axis xyz="0 1 0"/>
      <limit lower="${lower}" upper="${upper}" effort="${act['peak_torque']}" velocity="${act['no_load_speed']}"/>
      <xacro:if value="${with_exo}">
        <dynamics damping="${act['viscous_friction']}" friction="${act['coulomb_friction']}"/>
      </xacro:if>
    </joint>
  </xacro:macro>

  <xacro:macro name="hat">
    <link name="hat">
      <xacro:segment_inertial name="hat" length="${hat_length}" direction="1"/>
      <visual>
        <origin xyz="0 0 ${0.36 * hat_length}" rpy="0 0 0"/>
        <geometry><box size="${0.30 * hat_length} ${hip_width_child} ${0.72 * hat_length}"/></geometry>
        <xacro:skin/>
      </visual>
      <visual>
        <origin xyz="0 0 ${0.86 * hat_length}" rpy="0 0 0"/>
        <geometry><sphere radius="${0.14 * hat_length}"/></geometry>
        <xacro:skin/>
      </visual>
    </link>
  </xacro:macro>

  <xacro:macro name="hip_cradle">
    <xacro:fixed_part name="exo_hip_cradle" parent="hat"/>
    <link name="exo_hip_cradle">
      <xacro:axial_inertial mass="${exo_cfg['hip_cradle']['mass']}" z="${exo_cfg['hip_cradle']['com']}" iyy="${exo_cfg['hip_cradle']['inertia']}"/>
      <visual>  <!-- backplate behind the pelvis -->
        <origin xyz="${-0.17 * hat_length} 0 ${exo_cfg['hip_cradle']['com']}" rpy="0 0 0"/>
        <geometry><box size="0.012 ${hip_width} 0.10"/></geometry>
        <xacro:aluminium/>
      </visual>
      <visual>  <!-- aluminium arms and hip side plates -->
        <origin xyz="${-0.08 * hat_length} 0 0.04" rpy="0 0 0"/>
        <geometry><box size="${0.18 * hat_length} ${hip_width + 0.03} 0.02"/></geometry>
        <xacro:aluminium/>
      </visual>
    </link>
  </xacro:macro>

  <!-- One leg: side is left (y > 0) or right (y < 0). -->
  <xacro:macro name="leg" params="side sign">
    <xacro:sagittal_joint name="${side}_hip" parent="hat" child="${side}_thigh" y="${sign * hip_width / 2}" z="0" lower="${rom['hip'][0]}" upper="${rom['hip'][1]}"/>
    <link name="${side}_thigh">
      <xacro:segment_inertial name="thigh" length="${thigh_length_child}" direction="-1"/>
      <visual>
        <origin xyz="0 0 ${-thigh_length_child / 2}" rpy="0 0 0"/>
        <geometry><cylinder radius="${0.17 * thigh_length_child}" length="${thigh_length_child}"/></geometry>
        <xacro:skin/>
      </visual>
    </link>
    <xacro:sagittal_joint name="${side}_knee" parent="${side}_thigh" child="${side}_shank" y="0" z="${-thigh_length_child}" lower="${rom['knee'][0]}" upper="${rom['knee'][1]}"/>
    <link name="${side}_shank">
      <xacro:segment_inertial name="shank" length="${shank_length_child}" direction="-1"/>
      <visual>
        <origin xyz="0 0 ${-0.43 * shank_length_child}" rpy="0 0 0"/>
        <geometry><cylinder radius="${0.11 * shank_length_child}" length="${0.86 * shank_length_child}"/></geometry>
        <xacro:skin/>
      </visual>
      <visual>  <!-- foot -->
        <origin xyz="${0.12 * height * 0.5 - 0.03} 0 ${-0.93 * shank_length_child}" rpy="0 0 0"/>
        <geometry><box size="${0.152 * height} ${0.055 * height} ${0.14 * shank_length_child}"/></geometry>
        <xacro:skin/>
      </visual>
    </link>
    <joint name="${side}_foot_joint" type="fixed">  <!-- point foot at the shank tip -->
      <origin xyz="0 0 ${-shank_length_child}" rpy="0 0 0"/>
      <parent link="${side}_shank"/>
      <child link="${side}_foot"/>
    </joint>
    <link name="${side}_foot"/>
    <xacro:if value="${with_exo}">
      <xacro:exo_leg side="${side}" sign="${sign}"/>
    </xacro:if>
  </xacro:macro>

  <!-- Exoskeleton thigh subassembly (fixed part + sliding knee drive) and shank subassembly. -->
  <xacro:macro name="exo_leg" params="side sign">
    <xacro:property name="fixed" value="${exo_cfg['thigh_fixed_part']}"/>
    <xacro:property name="sliding" value="${exo_cfg['thigh_sliding_part']}"/>
    <xacro:property name="lateral" value="${sign * 0.06}"/>
    <xacro:fixed_part name="${side}_exo_thigh" parent="${side}_thigh"/>
    <link name="${side}_exo_thigh">
      <xacro:axial_inertial mass="${fixed['mass']}" z="${-fixed['com']}" iyy="${fixed['inertia']}"/>
      <visual>  <!-- hip actuator -->
        <origin xyz="0 ${lateral} 0" rpy="${pi / 2} 0 0"/>
        <geometry><cylinder radius="0.045" length="0.05"/></geometry>
        <xacro:actuator_black/>
      </visual>
      <visual>  <!-- thigh tube -->
        <origin xyz="0 ${lateral} ${-frame_thigh_length / 2}" rpy="0 0 0"/>
        <geometry><box size="0.04 0.02 ${frame_thigh_length}"/></geometry>
        <xacro:aluminium/>
      </visual>
    </link>
    <xacro:fixed_part name="${side}_exo_knee_drive" parent="${side}_thigh"/>
    <link name="${side}_exo_knee_drive">
      <xacro:axial_inertial mass="${sliding['mass']}" z="${sliding['offset'] - frame_thigh_length}" iyy="${sliding['inertia']}"/>
      <visual>  <!-- knee actuator at the frame's knee axis -->
        <origin xyz="0 ${lateral} ${-frame_thigh_length}" rpy="${pi / 2} 0 0"/>
        <geometry><cylinder radius="0.045" length="0.05"/></geometry>
        <xacro:actuator_black/>
      </visual>
    </link>
    <xacro:fixed_part name="${side}_exo_shank" parent="${side}_shank"/>
    <link name="${side}_exo_shank">
      <xacro:axial_inertial mass="${exo_cfg['shank']['mass']}" z="${-exo_cfg['shank']['com']}" iyy="${exo_cfg['shank']['inertia']}"/>
      <visual>  <!-- shank extension arm -->
        <origin xyz="0 ${lateral} ${-adj['shank_length_min'] / 2}" rpy="0 0 0"/>
        <geometry><box size="0.03 0.012 ${adj['shank_length_min']}"/></geometry>
        <xacro:aluminium/>
      </visual>
    </link>
  </xacro:macro>

  <xacro:macro name="pedexo_robot">
    <xacro:hat/>
    <xacro:if value="${with_exo}">
      <xacro:hip_cradle/>
    </xacro:if>
    <xacro:leg side="left" sign="1"/>
    <xacro:leg side="right" sign="-1"/>
  </xacro:macro>
</robot>
