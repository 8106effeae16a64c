<!--
  Quarter car with a displacement-sensitive twin-tube damper (dssa_mujoco).

  Bodies, bottom to top, one kinematic chain of vertical slide joints, each
  joint the motion of its body relative to its parent:
    road    mocap body; its height is the road profile under the tire
    wheel   unsprung mass: wheel, tire, hub, knuckle, brake
            joint wheel_z: wheel height
    tube    damper tube with the spring seat (half the coil spring's mass)
            joint bush: tube relative to the wheel, the bush deflection
    piston  piston with its rod and the top-mount inner sleeve
            joint stroke: piston relative to the tube, the damper stroke
    body    sprung mass (a quarter of the car)
            joint mount: body relative to the piston rod, the top mount
  One chain, not four free-standing bodies, so that MuJoCo's implicit
  integrators see the damping between bodies: they keep only the damping
  terms that fit the mass matrix's sparsity, which for separate bodies is
  diagonal.

  Force elements (fixed tendons on the joints, linear):
    bush           wheel/knuckle to tube, the lower rubber bush
    spring         tube spring seat to body, the coil spring
    washer_upper   piston rod to body, upper rubber washer of the top mount
    washer_lower   piston rod to body, lower rubber washer of the top mount
    damper         piston relative to tube: the damper stroke; the hydraulic
                   force acts on it through the actuator of the same name,
                   so its reaction reaches the body only through the washers.
  The tire is the actuators `tire`, `tire_stiffness` and `tire_damping` on
  the wheel joint: a unilateral spring-damper against the road, set every
  step by the simulation through their controls.

  Units SI (m, kg, s, N). z points up. Every joint coordinate is the
  displacement from the static equilibrium on a flat road, which is the pose
  written here; the simulation sets the spring lengths (preloads) so that
  this pose is in equilibrium under gravity, the gas force included.
  Stiffness, damping, masses and preloads below are placeholders: the
  scenario's [vehicle] table replaces them when the model is built.
  The damper stroke (tendon `damper`) is positive in extension.
-->
<mujoco model="quarter_car">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="1920" offheight="1080"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.95 0.95 0.97"
             width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.32 0.34" rgb2="0.26 0.26 0.28"
             width="256" height="256"/>
    <material name="asphalt" texture="grid" texrepeat="8 2" reflectance="0.05"/>
    <material name="rubber" rgba="0.08 0.08 0.08 1"/>
    <material name="rim" rgba="0.7 0.7 0.72 1"/>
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
    <default class="quarter_car">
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
    <camera name="side" pos="0 -2.1 0.7" xyaxes="1 0 0 0 0.05 1"/>

    <body name="road" mocap="true" childclass="quarter_car">
      <geom name="road_surface" type="box" size="3 0.6 0.05" pos="0 0 -0.05" material="asphalt"/>
      <site name="contact_patch" pos="0 0 0"/>
    </body>

    <body name="wheel" pos="0 0 0.3" childclass="quarter_car">
      <joint name="wheel_z"/>
      <inertial pos="0 0 0" mass="40" diaginertia="1.2 1.8 1.2"/>
      <geom name="tire" type="cylinder" size="0.3 0.1" euler="1.5708 0 0" material="rubber"/>
      <geom name="rim" type="cylinder" size="0.2 0.105" euler="1.5708 0 0" material="rim"/>
      <site name="wheel_center" pos="0 0 0"/>

      <body name="tube" pos="0 0 0">
        <joint name="bush"/>
        <inertial pos="0 0 0.2" mass="2.5" diaginertia="0.03 0.03 0.001"/>
        <geom name="bush" type="cylinder" size="0.035 0.03" euler="1.5708 0 0"
              material="rubber_mount" pos="0 -0.15 0"/>
        <geom name="tube" type="capsule" fromto="0 -0.15 0.02 0 -0.15 0.42" size="0.03"
              material="tube"/>
        <geom name="orifice_zone" type="cylinder" size="0.032 0.007" pos="0 -0.15 0.3"
              rgba="0.2 0.8 0.3 1"/>
        <geom name="spring_seat" type="cylinder" size="0.08 0.006" pos="0 -0.15 0.25"
              material="rim"/>
        <site name="spring_seat_lower" pos="0 -0.15 0.25"/>

        <body name="piston" pos="0 0 0.3">
          <joint name="stroke"/>
          <inertial pos="0 0 0.15" mass="1.0" diaginertia="0.01 0.01 0.0001"/>
          <geom name="piston" type="cylinder" size="0.026 0.01" pos="0 -0.15 0" material="chrome"/>
          <geom name="rod" type="capsule" fromto="0 -0.15 0 0 -0.15 0.38" size="0.01"
                material="chrome"/>
          <site name="rod_end" pos="0 -0.15 0.38"/>

          <body name="body" pos="0 0 0.4">
            <joint name="mount"/>
            <inertial pos="0 0 0.1" mass="400" diaginertia="40 40 40"/>
            <geom name="body" type="box" size="0.55 0.35 0.08" pos="0 0 0.1" material="paint"/>
            <geom name="top_mount" type="cylinder" size="0.05 0.02" pos="0 -0.15 -0.02"
                  material="rubber_mount"/>
            <site name="spring_seat_upper" pos="0 -0.15 -0.04"/>
            <site name="body_imu" pos="0 0 0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="bush" class="quarter_car" stiffness="1.5e6" damping="1000">
      <joint joint="bush" coef="1"/>
    </fixed>
    <!-- body minus tube: the stroke plus the top mount's travel -->
    <fixed name="spring" class="quarter_car" stiffness="25000">
      <joint joint="stroke" coef="1"/>
      <joint joint="mount" coef="1"/>
    </fixed>
    <!-- rod minus body: the washers are compressed (upper) and stretched
         (lower) as the body moves down on the rod -->
    <fixed name="washer_upper" class="quarter_car" stiffness="6e5" damping="300">
      <joint joint="mount" coef="-1"/>
    </fixed>
    <fixed name="washer_lower" class="quarter_car" stiffness="6e5" damping="300">
      <joint joint="mount" coef="-1"/>
    </fixed>
    <fixed name="damper" class="quarter_car">
      <joint joint="stroke" coef="1"/>
    </fixed>
    <!-- Drawn only: the coil between the spring seats. -->
    <spatial name="coil" class="spring_coil">
      <site site="spring_seat_lower"/>
      <site site="spring_seat_upper"/>
    </spatial>
  </tendon>

  <actuator>
    <!-- The damper, MuJoCo's engine plugin dssa.damper on the stroke. -->
    <plugin name="damper" class="dssa_damper" plugin="dssa.damper" instance="damper" tendon="damper"/>
    <!-- The tire against the road, set each step while in contact:
         force = ctrl[tire] + ctrl[tire_stiffness] * wheel_z
                 + ctrl[tire_damping] * wheel_z velocity
         (the damping term is integrated implicitly). -->
    <general name="tire" class="quarter_car" joint="wheel_z"/>
    <general name="tire_stiffness" class="quarter_car" joint="wheel_z"
             gaintype="affine" gainprm="0 1 0"/>
    <general name="tire_damping" class="quarter_car" joint="wheel_z"
             gaintype="affine" gainprm="0 0 1"/>
  </actuator>

  <sensor>
    <accelerometer name="body_acc" site="body_imu"/>
    <tendonpos name="damper_stroke" tendon="damper"/>
    <tendonvel name="damper_vel" tendon="damper"/>
    <tendonpos name="top_mount_defl" tendon="washer_upper"/>
    <tendonvel name="top_mount_vel" tendon="washer_upper"/>
    <actuatorfrc name="damper_force" actuator="damper"/>
    <actuatorfrc name="tire_force" actuator="tire"/>
    <framepos name="body_pos" objtype="site" objname="body_imu"/>
    <jointpos name="wheel_z" joint="wheel_z"/>
  </sensor>

  <keyframe>
    <key name="static" qpos="0 0 0 0" mpos="0 0 0"/>
  </keyframe>
</mujoco>
