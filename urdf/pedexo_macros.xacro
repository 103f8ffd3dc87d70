<?xml version="1.0"?>
<!--
  Macros of the pedexo URDF. Every number comes from config/child.yaml or
  config/exoskeleton.yaml (sources cited there); pedexo.child and pedexo.exoskeleton compute the
  same quantities in Python from the same files. The sizes of the visual and collision shapes
  are pedexo's own illustrative proportions: they are not used by the dynamics.
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" xmlns:drake="http://drake.mit.edu">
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
  <xacro:property name="_true" value="${('true', 'True', '1')}"/>
  <xacro:property name="_bool" value="${('true', 'True', '1', 'false', 'False', '0')}"/>
  <xacro:property name="with_exo" value="${xacro.arg('exo') in _true}"/>
  <xacro:property name="act" value="${exo_cfg['actuator']}"/>
  <xacro:property name="rom" value="${exo_cfg['range_of_motion']}"/>

  <!-- Root, transmissions and ros2_control (the entry file documents the arguments). -->
  <xacro:property name="base" value="${xacro.arg('base')}"/>
  <xacro:if value="${base not in ('floating', 'fixed')}">
    ${xacro.fatal("base:=" + base + " is invalid: expected floating or fixed")}
  </xacro:if>
  <xacro:if value="${xacro.arg('transmissions') not in _bool or xacro.arg('ros2_control') not in _bool}">
    ${xacro.fatal("transmissions and ros2_control take true or false")}
  </xacro:if>
  <xacro:property name="with_transmissions" value="${xacro.arg('transmissions') in _true}"/>
  <xacro:property name="with_ros2_control" value="${xacro.arg('ros2_control') in _true}"/>

  <!-- The point foot (child.yaml, foot): a tiny solid sphere of the contact radius. -->
  <xacro:property name="foot_mass" value="${cfg['foot']['mass']}"/>
  <xacro:property name="contact_radius" value="${cfg['foot']['contact_radius']}"/>
  <xacro:property name="foot_inertia" value="${0.4 * foot_mass * contact_radius ** 2}"/>

  <!-- The rocker foot (foot:=rocker; child.yaml, rocker): a circular arc of radius
       rocker_radius under the shank, rolling on the ground. The foot frame is the arc's centre,
       rocker_radius above the shank tip and rocker_offset in front of the shank axis, so the
       arc's lowest point is rocker_offset ahead of the point foot when the shank is vertical
       (the roll-over shape lies in front of the ankle). Collision: a cylinder (axis y) of that radius,
       which touches flat ground at its lowest point like the arc (MuJoCo, Bullet and Drake
       collide cylinders with planes). -->
  <xacro:property name="foot_type" value="${xacro.arg('foot')}"/>
  <xacro:if value="${foot_type not in ('point', 'rocker')}">
    ${xacro.fatal("foot:=" + foot_type + " is invalid: expected point or rocker")}
  </xacro:if>
  <xacro:property name="rocker" value="${foot_type == 'rocker'}"/>
  <xacro:property name="rocker_radius" value="${float(xacro.arg('rocker_radius')) if xacro.arg('rocker_radius') != '' else cfg['rocker']['radius_fraction'] * height}"/>
  <xacro:property name="foot_length" value="${cfg['rocker']['foot_length_fraction'] * height}"/>
  <xacro:property name="rocker_offset" value="${float(xacro.arg('rocker_offset')) if xacro.arg('rocker_offset') != '' else cfg['rocker']['offset_fraction'] * foot_length}"/>

  <!-- Looks: the child semi-transparent, the exoskeleton metallic. -->
  <xacro:property name="colors" value="${dict(skin='0.96 0.78 0.66 0.45', aluminium='0.72 0.74 0.78 1.0', actuator='0.15 0.15 0.17 1.0')}"/>
  <xacro:macro name="skin">
    <material name="skin"><color rgba="${colors['skin']}"/></material>
  </xacro:macro>

  <!-- A shape that is both visual and collision geometry; material: a key of colors. -->
  <xacro:macro name="shape" params="material *origin *geometry">
    <visual>
      <xacro:insert_block name="origin"/>
      <xacro:insert_block name="geometry"/>
      <material name="${material}"><color rgba="${colors[material]}"/></material>
    </visual>
    <collision>
      <xacro:insert_block name="origin"/>
      <xacro:insert_block name="geometry"/>
    </collision>
  </xacro:macro>

  <!-- Inertial with the CoM on the link's z axis at z [m] and principal axes along the link's
       axes. iyy [kg m2] is the sagittal inertia about the CoM (the one the planar model uses). -->
  <xacro:macro name="principal_inertial" params="mass z ixx iyy izz">
    <inertial>
      <origin xyz="0 0 ${z}" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${ixx}" ixy="0" ixz="0" iyy="${iyy}" iyz="0" izz="${izz}"/>
    </inertial>
  </xacro:macro>

  <!-- A child segment from Winter's fractions: mass, CoM along -z (or +z for the HAT), sagittal
       inertia iyy; ixx = iyy and izz = k iyy from de Leva's radii of gyration (child.yaml).
       spare_mass [kg] at spare_z, a solid sphere of inertia spare_inertia [kg m2], is taken out
       of the segment (for the foot link): segment + spare is the segment, to rounding. -->
  <xacro:property name="izz_ratio" value="${dict((n, python.sum(r[2] ** 2 / ((r[0] ** 2 + r[1] ** 2) / 2) for r in (g['female'], g['male'])) / 2) for n, g in cfg['de_leva_gyration'].items())}"/>
  <xacro:macro name="segment_inertial" params="name length direction spare_mass:=0 spare_z:=0 spare_inertia:=0">
    <xacro:property name="m" value="${seg[name]['mass_fraction'] * body_mass}"/>
    <xacro:property name="z" value="${direction * seg[name]['com_fraction'] * length}"/>
    <xacro:property name="rg" value="${seg[name]['gyration_fraction'] * length}"/>
    <xacro:property name="iyy" value="${m * rg * rg}"/>
    <xacro:if value="${spare_mass == 0}">
      <xacro:principal_inertial mass="${m}" z="${z}" ixx="${iyy}" iyy="${iyy}" izz="${izz_ratio[name] * iyy}"/>
    </xacro:if>
    <xacro:unless value="${spare_mass == 0}">
      <xacro:property name="rest_z" value="${(m * z - spare_mass * spare_z) / (m - spare_mass)}"/>
      <xacro:property name="i" value="${iyy - spare_inertia - (m - spare_mass) * (rest_z - z) ** 2 - spare_mass * (spare_z - z) ** 2}"/>
      <xacro:principal_inertial mass="${m - spare_mass}" z="${rest_z}" ixx="${i}" iyy="${i}"
                                izz="${izz_ratio[name] * iyy - spare_inertia}"/>
    </xacro:unless>
  </xacro:macro>

  <!-- An exoskeleton part (Table 4): mass, CoM on z, sagittal inertia iyy; ixx and izz of the
       uniform box of cross-section a x b (exoskeleton.yaml) with that sagittal inertia. -->
  <xacro:macro name="part_inertial" params="part z">
    <xacro:property name="m" value="${part['mass']}"/>
    <xacro:property name="a" value="${part['section'][0]}"/>
    <xacro:property name="b" value="${part['section'][1]}"/>
    <xacro:if value="${12 * part['inertia'] / m &lt;= a * a}">
      ${xacro.fatal("section too deep for the inertia of a part")}
    </xacro:if>
    <xacro:principal_inertial mass="${m}" z="${z}" ixx="${part['inertia'] + m * (b * b - a * a) / 12}"
                              iyy="${part['inertia']}" izz="${m * (a * a + b * b) / 12}"/>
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

  <!-- The root: a massless base_link at the hip axis, rigidly holding the HAT. Its inertial is
       written out with zero mass: an empty link gets a default 1 kg in pybullet and urchin. -->
  <xacro:macro name="base">
    <xacro:if value="${base == 'fixed'}">
      <link name="world"/>
      <joint name="world_joint" type="fixed">
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <parent link="world"/>
        <child link="base_link"/>
      </joint>
    </xacro:if>
    <link name="base_link">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="0"/>
        <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
      </inertial>
    </link>
    <joint name="hat_joint" type="fixed">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <parent link="base_link"/>
      <child link="hat"/>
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
      <collision>  <!-- the trunk, from the top of the thigh cylinders (that swing below it) up -->
        <origin xyz="0 0 ${0.5 * (0.72 * hat_length + 0.17 * thigh_length_child)}" rpy="0 0 0"/>
        <geometry><box size="${0.30 * hat_length} ${hip_width_child} ${0.72 * hat_length - 0.17 * thigh_length_child}"/></geometry>
      </collision>
      <xacro:shape material="skin">
        <origin xyz="0 0 ${0.86 * hat_length}" rpy="0 0 0"/>
        <geometry><sphere radius="${0.14 * hat_length}"/></geometry>
      </xacro:shape>
    </link>
  </xacro:macro>

  <xacro:macro name="hip_cradle">
    <xacro:fixed_part name="exo_hip_cradle" parent="hat"/>
    <link name="exo_hip_cradle">
      <xacro:part_inertial part="${exo_cfg['hip_cradle']}" z="${exo_cfg['hip_cradle']['com']}"/>
      <!-- backplate behind the pelvis -->
      <xacro:shape material="aluminium">
        <origin xyz="${-0.17 * hat_length} 0 ${exo_cfg['hip_cradle']['com']}" rpy="0 0 0"/>
        <geometry><box size="0.012 ${hip_width} 0.10"/></geometry>
      </xacro:shape>
      <!-- aluminium arms and hip side plates -->
      <xacro:shape material="aluminium">
        <origin xyz="${-0.08 * hat_length} 0 0.04" rpy="0 0 0"/>
        <geometry><box size="${0.18 * hat_length} ${hip_width + 0.03} 0.02"/></geometry>
      </xacro:shape>
    </link>
  </xacro:macro>

  <!-- One leg: side is left (y > 0) or right (y < 0). -->
  <xacro:macro name="leg" params="side sign">
    <xacro:sagittal_joint name="${side}_hip" parent="hat" child="${side}_thigh" y="${sign * hip_width / 2}" z="0" lower="${rom['hip'][0]}" upper="${rom['hip'][1]}"/>
    <link name="${side}_thigh">
      <xacro:segment_inertial name="thigh" length="${thigh_length_child}" direction="-1"/>
      <xacro:shape material="skin">
        <origin xyz="0 0 ${-thigh_length_child / 2}" rpy="0 0 0"/>
        <geometry><cylinder radius="${0.17 * thigh_length_child}" length="${thigh_length_child}"/></geometry>
      </xacro:shape>
    </link>
    <xacro:sagittal_joint name="${side}_knee" parent="${side}_thigh" child="${side}_shank" y="0" z="${-thigh_length_child}" lower="${rom['knee'][0]}" upper="${rom['knee'][1]}"/>
    <link name="${side}_shank">
      <!-- Winter's shank (leg and foot) minus the foot link's mass at the shank tip. -->
      <xacro:segment_inertial name="shank" length="${shank_length_child}" direction="-1"
                              spare_mass="${foot_mass}" spare_z="${-shank_length_child}" spare_inertia="${foot_inertia}"/>
      <xacro:shape material="skin">
        <origin xyz="0 0 ${-0.43 * shank_length_child}" rpy="0 0 0"/>
        <geometry><cylinder radius="${0.11 * shank_length_child}" length="${0.86 * shank_length_child}"/></geometry>
      </xacro:shape>
      <visual>  <!-- foot (looks only: the contact is the point foot's sphere) -->
        <origin xyz="${0.12 * height * 0.5 - 0.03} 0 ${-0.93 * shank_length_child}" rpy="0 0 0"/>
        <geometry><box size="${0.152 * height} ${0.055 * height} ${0.14 * shank_length_child}"/></geometry>
        <xacro:skin/>
      </visual>
    </link>
    <joint name="${side}_foot_joint" type="fixed">  <!-- point foot at the shank tip, or the rocker's centre -->
      <origin xyz="${rocker_offset if rocker else 0} 0 ${-shank_length_child + (rocker_radius if rocker else 0)}" rpy="0 0 0"/>
      <parent link="${side}_shank"/>
      <child link="${side}_foot"/>
    </joint>
    <link name="${side}_foot">  <!-- the contact point of the model, and the contact sphere -->
      <xacro:principal_inertial mass="${foot_mass}" z="0" ixx="${foot_inertia}" iyy="${foot_inertia}" izz="${foot_inertia}"/>
      <xacro:unless value="${rocker}">
        <collision name="${side}_foot_contact">
          <origin xyz="0 0 0" rpy="0 0 0"/>
          <geometry><sphere radius="${contact_radius}"/></geometry>
        </collision>
      </xacro:unless>
      <xacro:if value="${rocker}">
        <collision name="${side}_foot_contact">
          <origin xyz="0 0 0" rpy="${pi / 2} 0 0"/>
          <geometry><cylinder radius="${rocker_radius}" length="${cfg['rocker']['width_fraction'] * height}"/></geometry>
        </collision>
        <visual name="${side}_sole">  <!-- the sole, heel to toe (child.yaml): where the arc may touch -->
          <origin xyz="${0.5 * (cfg['rocker']['toe_fraction'] - cfg['rocker']['heel_fraction']) * foot_length - rocker_offset} 0 ${-rocker_radius + 0.005}" rpy="0 0 0"/>
          <geometry><box size="${(cfg['rocker']['toe_fraction'] + cfg['rocker']['heel_fraction']) * foot_length} ${cfg['rocker']['width_fraction'] * height} 0.01"/></geometry>
          <material name="aluminium"><color rgba="${colors['aluminium']}"/></material>
        </visual>
      </xacro:if>
    </link>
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
      <xacro:part_inertial part="${fixed}" z="${-fixed['com']}"/>
      <!-- hip actuator -->
      <xacro:shape material="actuator">
        <origin xyz="0 ${lateral} 0" rpy="${pi / 2} 0 0"/>
        <geometry><cylinder radius="0.045" length="0.05"/></geometry>
      </xacro:shape>
      <!-- thigh tube -->
      <xacro:shape material="aluminium">
        <origin xyz="0 ${lateral} ${-frame_thigh_length / 2}" rpy="0 0 0"/>
        <geometry><box size="0.04 0.02 ${frame_thigh_length}"/></geometry>
      </xacro:shape>
    </link>
    <xacro:fixed_part name="${side}_exo_knee_drive" parent="${side}_thigh"/>
    <link name="${side}_exo_knee_drive">
      <xacro:part_inertial part="${sliding}" z="${sliding['offset'] - frame_thigh_length}"/>
      <!-- knee actuator at the frame's knee axis -->
      <xacro:shape material="actuator">
        <origin xyz="0 ${lateral} ${-frame_thigh_length}" rpy="${pi / 2} 0 0"/>
        <geometry><cylinder radius="0.045" length="0.05"/></geometry>
      </xacro:shape>
    </link>
    <xacro:fixed_part name="${side}_exo_shank" parent="${side}_shank"/>
    <link name="${side}_exo_shank">
      <xacro:part_inertial part="${exo_cfg['shank']}" z="${-exo_cfg['shank']['com']}"/>
      <!-- shank extension arm -->
      <xacro:shape material="aluminium">
        <origin xyz="0 ${lateral} ${-adj['shank_length_min'] / 2}" rpy="0 0 0"/>
        <geometry><box size="0.03 0.012 ${adj['shank_length_min']}"/></geometry>
      </xacro:shape>
    </link>
  </xacro:macro>

  <!-- ROS 1 / Drake transmissions: one actuator per joint, the gear ratio, and for Drake the
       rotor inertia that gives the reflected inertia rotor_inertia * gear_ratio^2 of
       exoskeleton.yaml (Drake adds it to the mass matrix, like BipedModel(armature=...); the
       paper's model has none). The effort and velocity limits are those of the joints. -->
  <xacro:macro name="transmission" params="joint">
    <transmission name="${joint}_transmission">
      <type>transmission_interface/SimpleTransmission</type>
      <joint name="${joint}">
        <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
      </joint>
      <actuator name="${joint}_motor">
        <mechanicalReduction>${act['gear_ratio']}</mechanicalReduction>
        <drake:gear_ratio value="${act['gear_ratio']}"/>
        <drake:rotor_inertia value="${act['reflected_inertia'] / act['gear_ratio'] ** 2}"/>
      </actuator>
    </transmission>
  </xacro:macro>

  <!-- ros2_control: effort command, position/velocity/effort state, the joint's transmission,
       and the actuator data as joint parameters for the hardware interface. -->
  <xacro:macro name="ros2_control_joint" params="joint">
    <joint name="${joint}">
      <command_interface name="effort">
        <param name="min">${-act['peak_torque']}</param>
        <param name="max">${act['peak_torque']}</param>
      </command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
      <state_interface name="effort"/>
      <param name="velocity_limit">${act['no_load_speed']}</param>
      <param name="continuous_torque">${act['continuous_torque']}</param>
      <param name="reflected_inertia">${act['reflected_inertia']}</param>
      <param name="viscous_friction">${act['viscous_friction']}</param>
      <param name="coulomb_friction">${act['coulomb_friction']}</param>
      <param name="static_friction">${act['static_friction']}</param>
    </joint>
  </xacro:macro>
  <xacro:macro name="ros2_control_transmission" params="joint">
    <transmission name="${joint}_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="${joint}_motor" role="actuator1"/>
      <joint name="${joint}" role="joint1">
        <mechanical_reduction>${act['gear_ratio']}</mechanical_reduction>
        <offset>0.0</offset>
      </joint>
    </transmission>
  </xacro:macro>
  <xacro:macro name="ros2_control">
    <ros2_control name="pedexo" type="system">
      <hardware>
        <plugin>$(arg ros2_control_plugin)</plugin>
      </hardware>
      <xacro:ros2_control_joint joint="left_hip"/>
      <xacro:ros2_control_joint joint="left_knee"/>
      <xacro:ros2_control_joint joint="right_hip"/>
      <xacro:ros2_control_joint joint="right_knee"/>
      <xacro:ros2_control_transmission joint="left_hip"/>
      <xacro:ros2_control_transmission joint="left_knee"/>
      <xacro:ros2_control_transmission joint="right_hip"/>
      <xacro:ros2_control_transmission joint="right_knee"/>
    </ros2_control>
  </xacro:macro>

  <!-- MuJoCo's URDF importer: keep the links joined by fixed joints as named bodies (the feet),
       take masses from the inertials only, and make the collision shapes its geoms. -->
  <xacro:macro name="mujoco">
    <mujoco>
      <compiler fusestatic="false" discardvisual="true" inertiafromgeom="false" angle="radian"/>
    </mujoco>
  </xacro:macro>

  <xacro:macro name="pedexo_robot">
    <xacro:base/>
    <xacro:hat/>
    <xacro:if value="${with_exo}">
      <xacro:hip_cradle/>
    </xacro:if>
    <xacro:leg side="left" sign="1"/>
    <xacro:leg side="right" sign="-1"/>
    <xacro:if value="${with_transmissions}">
      <xacro:transmission joint="left_hip"/>
      <xacro:transmission joint="left_knee"/>
      <xacro:transmission joint="right_hip"/>
      <xacro:transmission joint="right_knee"/>
    </xacro:if>
    <xacro:if value="${with_ros2_control}">
      <xacro:ros2_control/>
    </xacro:if>
    <xacro:mujoco/>
  </xacro:macro>
</robot>
