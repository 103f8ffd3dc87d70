<?xml version="1.0"?>
<!--
  pedexo: a child (planar five-link body) wearing the adjustable hip-knee exoskeleton.
  Entry file: arguments only. SI units (m, kg). Frames: x forward, y left, z up.

    xacro pedexo.urdf.xacro age:=8                         child of Table 1 (ages 6-11)
    xacro pedexo.urdf.xacro height:=1.30 mass:=29.5        measured child
    xacro pedexo.urdf.xacro age:=8 hip_width:=0.207 thigh_length:=0.328 exo:=false

  hip_width / thigh_length are the frame settings; left empty they follow the child's own
  dimensions (the configuration of the paper's Tables 4 and 6). pedexo.fit_exoskeleton()
  chooses the hole of the thigh tube and checks every range before it renders this file.

  Arguments: age [yr] (used when height is empty), height [m] and mass [kg] of a measured
  child, child_thigh_length / child_shank_length / child_hip_width [m] measured segment
  dimensions (else Winter's fractions of the height), hip_width / thigh_length [m] frame
  settings, exo (true: the child in the exoskeleton, false: the child alone), foot (point: the
  paper's point feet; rocker: circular-arc feet of radius rocker_radius [m] whose centre is
  rocker_offset [m] in front of the shank axis, by default 0.18 H and 0.1 foot lengths,
  config/child.yaml, rocker).

  Consumers: base (floating: the massless base_link at the hip axis is the root, for a floating
  base added by the simulator, e.g. pedexo's planar root x, z, pitch; fixed: a world link
  holds base_link with a fixed joint, as ROS descriptions do), transmissions (true: a
  <transmission> per actuated joint, with the gear ratio and Drake's rotor inertia; Drake then
  finds four actuators), ros2_control (true: a <ros2_control> system with the four joints,
  effort command interfaces, their limits, friction and reflected inertia; the hardware plugin
  is ros2_control_plugin). The feet (left_foot, right_foot) are tiny bodies at the shank tips,
  the model's contact points, each with a small contact sphere (config/child.yaml, foot); every
  link has collision shapes.
  The <mujoco> element keeps MuJoCo's importer from merging the fixed links (feet included).
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" xmlns:drake="http://drake.mit.edu" name="pedexo">
  <xacro:arg name="age" default="8"/>
  <xacro:arg name="height" default=""/>
  <xacro:arg name="mass" default=""/>
  <xacro:arg name="child_thigh_length" default=""/>
  <xacro:arg name="child_shank_length" default=""/>
  <xacro:arg name="child_hip_width" default=""/>
  <xacro:arg name="hip_width" default=""/>
  <xacro:arg name="thigh_length" default=""/>
  <xacro:arg name="exo" default="true"/>
  <xacro:arg name="foot" default="point"/>
  <xacro:arg name="rocker_radius" default=""/>
  <xacro:arg name="rocker_offset" default=""/>
  <xacro:arg name="base" default="floating"/>
  <xacro:arg name="transmissions" default="false"/>
  <xacro:arg name="ros2_control" default="false"/>
  <xacro:arg name="ros2_control_plugin" default="mock_components/GenericSystem"/>

  <xacro:include filename="pedexo_macros.xacro"/>
  <xacro:pedexo_robot/>
</robot>
