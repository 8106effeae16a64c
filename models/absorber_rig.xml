<!--
  The seed's 3-DOF absorber model (its Fig. 6), dssa_mujoco.

  Bodies, one kinematic chain of vertical slide joints (see quarter_car.xml
  for why a chain), each joint relative to its parent:
    tube    m2: damper tube, spring tray, rubber bush, half the coil spring
            joint tube_z: tube height
    piston  m3: piston, rod and the upper and lower rubber washers
            joint stroke: piston relative to the tube, the damper stroke
    body    m1: sprung mass with half the coil spring
            joint mount: body relative to the piston rod
    road    mocap body drawn as the base joint; its height is the base
            motion x0

  Force elements:
    spring         tube to body, coil spring k (fixed tendon)
    washer_upper   piston to body, ku, cu (fixed tendon)
    washer_lower   piston to body, kl, cl (fixed tendon)
    damper         piston relative to tube, the stroke; the hydraulic force
                   acts on it through the actuator `damper`
    bush           tube to base, kd, cd: stiffness and damping of the joint
                   tube_z plus the actuator `base`, which applies the base
                   motion's share kd x0 + cd x0' set every step.

  Equations of motion (derived from the energy functions in the docs):
    M X'' + C X' + K X = Kd x0 + Cd x0' + (damper force on the stroke)

  Units SI. z up. Joint coordinates are displacements from the static
  equilibrium, the pose written here; preloads and parameters come from the
  scenario's [vehicle] table when the model is built.
-->
<mujoco model="absorber_rig">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="1920" offheight="1080"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.95 0.95 0.97"
             width="256" height="256"/>
    <material name="steel" rgba="0.45 0.45 0.5 1"/>
    <material name="tube" rgba="0.15 0.35 0.75 1"/>
    <material name="chrome" rgba="0.85 0.85 0.88 1" reflectance="0.3"/>
    <material name="paint" rgba="0.75 0.12 0.10 1"/>
    <material name="rubber_mount" rgba="0.2 0.2 0.2 1"/>
  </asset>

  <extension>
    <plugin plugin="dssa.damper">
      <!-- The scenario's [damper] table replaces this configuration. -->
      <instance name="damper">
        <config key="mode" value="dssa"/>
      </instance>
    </plugin>
  </extension>

  <default>
    <default class="rig">
      <joint type="slide" axis="0 0 1"/>
      <geom contype="0" conaffinity="0" group="2"/>
      <site group="4" size="0.012" rgba="1 0.6 0 1"/>
      <tendon width="0.004" rgba="0.9 0.9 0.2 1"/>
      <general gaintype="fixed" gainprm="1"/>
      <default class="spring_coil">
        <tendon width="0.03" rgba="0.85 0.75 0.15 0.45"/>
      </default>
      <!-- The damper: a dssa.damper plugin actuator whose ctrl carries the damper's
           implicit tangent to MuJoCo's implicit integrator. -->
      <default class="dssa_damper">
        <general gaintype="affine" gainprm="0 0 1" biastype="none"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 -2 3" dir="0 0.6 -1" directional="true"/>
    <camera name="side" pos="0 -1.7 0.6" xyaxes="1 0 0 0 0.05 1"/>

    <body name="road" mocap="true" childclass="rig">
      <geom name="base_plate" type="box" size="0.2 0.2 0.02" pos="0 0 0.05" material="steel"/>
    </body>

    <body name="tube" pos="0 0 0.1" childclass="rig">
      <joint name="tube_z"/>
      <inertial pos="0 0 0.2" mass="2.5" diaginertia="0.03 0.03 0.001"/>
      <geom name="bush" type="cylinder" size="0.035 0.03" euler="1.5708 0 0" material="rubber_mount"/>
      <geom name="tube" type="capsule" fromto="0 0 0.02 0 0 0.42" size="0.03" material="tube"/>
      <geom name="orifice_zone" type="cylinder" size="0.032 0.007" pos="0 0 0.3"
            rgba="0.2 0.8 0.3 1"/>
      <geom name="spring_seat" type="cylinder" size="0.08 0.006" pos="0 0 0.25" material="steel"/>
      <site name="spring_seat_lower" pos="0 0 0.25"/>

      <body name="piston" pos="0 0 0.3">
        <joint name="stroke"/>
        <inertial pos="0 0 0.15" mass="1.0" diaginertia="0.01 0.01 0.0001"/>
        <geom name="piston" type="cylinder" size="0.026 0.01" material="chrome"/>
        <geom name="rod" type="capsule" fromto="0 0 0 0 0 0.38" size="0.01" material="chrome"/>

        <body name="body" pos="0 0 0.4">
          <joint name="mount"/>
          <inertial pos="0 0 0.1" mass="400" diaginertia="40 40 40"/>
          <geom name="body" type="box" size="0.3 0.3 0.08" pos="0 0 0.1" material="paint"/>
          <geom name="top_mount" type="cylinder" size="0.05 0.02" pos="0 0 -0.02"
                material="rubber_mount"/>
          <site name="spring_seat_upper" pos="0 0 -0.04"/>
          <site name="body_imu" pos="0 0 0.1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="spring" class="rig" stiffness="25000">
      <joint joint="stroke" coef="1"/>
      <joint joint="mount" coef="1"/>
    </fixed>
    <fixed name="washer_upper" class="rig" stiffness="6e5" damping="300">
      <joint joint="mount" coef="-1"/>
    </fixed>
    <fixed name="washer_lower" class="rig" stiffness="6e5" damping="300">
      <joint joint="mount" coef="-1"/>
    </fixed>
    <fixed name="damper" class="rig">
      <joint joint="stroke" coef="1"/>
    </fixed>
    <spatial name="coil" class="spring_coil">
      <site site="spring_seat_lower"/>
      <site site="spring_seat_upper"/>
    </spatial>
  </tendon>

  <actuator>
    <!-- The damper, MuJoCo's engine plugin dssa.damper on the stroke. -->
    <plugin name="damper" class="dssa_damper" plugin="dssa.damper" instance="damper" tendon="damper"/>
    <general name="base" class="rig" joint="tube_z"/>
  </actuator>

  <sensor>
    <accelerometer name="body_acc" site="body_imu"/>
    <tendonpos name="damper_stroke" tendon="damper"/>
    <tendonvel name="damper_vel" tendon="damper"/>
    <tendonpos name="top_mount_defl" tendon="washer_upper"/>
    <tendonvel name="top_mount_vel" tendon="washer_upper"/>
    <actuatorfrc name="damper_force" actuator="damper"/>
    <actuatorfrc name="base_force" actuator="base"/>
    <framepos name="body_pos" objtype="site" objname="body_imu"/>
  </sensor>

  <keyframe>
    <key name="static" qpos="0 0 0" mpos="0 0 0"/>
  </keyframe>
</mujoco>
