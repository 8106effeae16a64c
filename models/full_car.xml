<!--
  Full car with four displacement-sensitive twin-tube dampers (dssa_mujoco).

  Axes ISO 8855: x forward, y left, z up; the origin of the body frame is the
  sprung body's centre of mass.  Angles in rad: pitch (joint `pitch`, about
  +y) positive nose down, roll (joint `roll`, about +x) positive left side
  up.

  Bodies, one tree of joints, each joint the motion of its body relative to
  its parent:
    body          sprung mass (body, engine, passengers), at its centre of mass
                  joints heave (slide z), pitch (hinge y), roll (hinge x)
    <c>_piston    per corner c in fl, fr, rl, rr: piston, rod and top-mount sleeve
                  joint <c>_mount: the body relative to the rod, the top mount
    <c>_tube      damper tube with the spring seat
                  joint <c>_stroke: the piston relative to the tube, the damper
                  stroke, positive in extension
    <c>_wheel     unsprung mass: wheel, tire, hub, knuckle, brake
                  joint <c>_bush: the tube relative to the wheel, the bush
  The corner joints slide along the body's -z, so that each coordinate means
  what it means in quarter_car.xml (body above rod, piston above tube, tube
  above wheel).  A corner is a chain below the body, not bodies of its own,
  so that MuJoCo's implicit step sees the damping between the parts, the
  stroke velocity above all (quarter_car.xml says why).  Every corner part
  sits at the height of the centre of mass (its geoms are drawn lower), so
  pitch and roll move it vertically only: the mass matrix is that of the
  linear vertical model at the ride pose.

  Force elements (fixed tendons, linear), per corner:
    <c>_bush           wheel/knuckle to tube, the lower rubber bush
    <c>_spring         tube spring seat to body, the coil spring (stroke + mount)
    <c>_washer_upper   rod to body, upper rubber washer of the top mount
    <c>_washer_lower   rod to body, lower rubber washer of the top mount
    <c>_tire           the wheel's height at the ride pose's small angles:
                       heave - x pitch + y roll - (mount + stroke + bush)
  and per axle the anti-roll bar arb_front, arb_rear: a spring on the left
  minus the right suspension deflection (body above wheel), stiffness the
  bar's roll stiffness over the track squared.
  Actuators, per corner: <c>_damper on the stroke joint, the damper (the
  engine plugin dssa.damper, instance <c>_damper); <c>_tire, <c>_tire_stiffness and
  <c>_tire_damping on the tendon <c>_tire, a unilateral spring-damper
  against the road under that wheel, set every step by the simulation
  through their controls.  The mocap bodies <c>_road
  only draw the road under each wheel.

  Units SI (m, kg, s, N, rad).  Every joint coordinate is the displacement
  from the static equilibrium on a flat road, which is the pose written
  here; the package sets the spring lengths (preloads) so that this pose is
  in equilibrium under gravity, each corner carrying its share of the weight
  from the position of the centre of mass, the dampers' gas forces included.
  Masses, inertias, corner positions, stiffnesses, damping and preloads below
  are placeholders equal to the package defaults; the scenario's [vehicle]
  table replaces them when the model is built (dssa_mujoco/vehicles/full_car_model.py).
-->
<mujoco model="full_car">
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
    <material name="asphalt" texture="grid" texrepeat="16 4" reflectance="0.05"/>
    <material name="rubber" rgba="0.08 0.08 0.08 1"/>
    <material name="rim" rgba="0.7 0.7 0.72 1"/>
    <material name="tube" rgba="0.15 0.35 0.75 1"/>
    <material name="chrome" rgba="0.85 0.85 0.88 1" reflectance="0.3"/>
    <material name="paint" rgba="0.75 0.12 0.10 0.3"/>
    <material name="rubber_mount" rgba="0.2 0.2 0.2 1"/>
  </asset>

  <extension>
    <plugin plugin="dssa.damper">
      <!-- The scenario's [damper] tables (per axle) replace these configurations. -->
      <instance name="fl_damper"><config key="mode" value="dssa"/></instance>
      <instance name="fr_damper"><config key="mode" value="dssa"/></instance>
      <instance name="rl_damper"><config key="mode" value="dssa"/></instance>
      <instance name="rr_damper"><config key="mode" value="dssa"/></instance>
    </plugin>
  </extension>

  <default>
    <default class="full_car">
      <joint type="slide" axis="0 0 -1"/>
      <geom contype="0" conaffinity="0" group="2"/>
      <site group="4" size="0.012" rgba="1 0.6 0 1"/>
      <tendon width="0.004" rgba="0.9 0.9 0.2 1"/>
      <general gaintype="fixed" gainprm="1" biastype="affine" biasprm="0 0 0"/>
      <default class="spring_coil">
        <tendon width="0.03" rgba="0.85 0.75 0.15 0.45"/>
      </default>
      <!-- The dampers: dssa.damper plugin actuators whose ctrl carries the damper's
           implicit tangent to MuJoCo's implicit integrator. -->
      <default class="dssa_damper">
        <general gaintype="affine" gainprm="0 0 1" biastype="none"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 -3 5" dir="0 0.5 -1" directional="true"/>
    <camera name="three_quarter" pos="3.9 -3.4 1.5" xyaxes="0.629 0.777 -0.000 -0.148 0.120 0.982"/>
    <camera name="side" pos="-0.3 -5.5 0.8" xyaxes="1 0 0 0 0.05 1"/>
    <geom name="ground" type="plane" size="12 4 0.1" pos="0 0 -0.002" material="asphalt"
          contype="0" conaffinity="0"/>
    <body name="fl_road" mocap="true" pos="1.08 0.79 0" childclass="full_car">
      <geom name="fl_road_patch" type="box" size="0.35 0.13 0.02" pos="0 0 -0.02"
            material="asphalt"/>
    </body>
    <body name="fr_road" mocap="true" pos="1.08 -0.79 0" childclass="full_car">
      <geom name="fr_road_patch" type="box" size="0.35 0.13 0.02" pos="0 0 -0.02"
            material="asphalt"/>
    </body>
    <body name="rl_road" mocap="true" pos="-1.62 0.78 0" childclass="full_car">
      <geom name="rl_road_patch" type="box" size="0.35 0.13 0.02" pos="0 0 -0.02"
            material="asphalt"/>
    </body>
    <body name="rr_road" mocap="true" pos="-1.62 -0.78 0" childclass="full_car">
      <geom name="rr_road_patch" type="box" size="0.35 0.13 0.02" pos="0 0 -0.02"
            material="asphalt"/>
    </body>

    <body name="body" pos="0 0 0.55" childclass="full_car">
      <joint name="heave" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      <joint name="roll" type="hinge" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="1400" diaginertia="500 2200 2700"/>
      <geom name="body_floor" type="box" size="2.2 0.82 0.04" pos="-0.27 0 0.2" material="paint"/>
      <geom name="body_cabin" type="box" size="1.2 0.72 0.26" pos="-0.45 0 0.5" material="paint"/>
      <site name="body_imu" pos="0 0 0"/>
      <site name="driver_seat" pos="-0.25 0.37 0"/>

      <!-- front left corner -->
      <!-- The parts do not turn with the body in a car (the wheel spins
           free, the strut is guided): no rotational inertia to speak of. -->
      <body name="fl_piston" pos="1.08 0.79 0">
        <joint name="fl_mount"/>
        <inertial pos="0 0 0" mass="1.0" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="fl_rod" type="capsule" fromto="0 -0.12 0.15 0 -0.12 -0.12" size="0.012"
              material="chrome"/>
        <geom name="fl_top_mount" type="cylinder" size="0.05 0.02" pos="0 -0.12 0.15"
              material="rubber_mount"/>
        <site name="fl_spring_seat_upper" pos="0 -0.12 0.13"/>
        <body name="fl_tube" pos="0 0 0">
          <joint name="fl_stroke"/>
          <inertial pos="0 0 0" mass="2.5" diaginertia="1e-6 1e-6 1e-6"/>
          <geom name="fl_tube" type="capsule" fromto="0 -0.12 -0.1 0 -0.12 -0.25" size="0.03"
                material="tube"/>
          <geom name="fl_orifice_zone" type="cylinder" size="0.038 0.025" pos="0 -0.12 -0.12"
                rgba="0.2 0.8 0.3 1"/>
          <geom name="fl_spring_seat" type="cylinder" size="0.08 0.006" pos="0 -0.12 -0.15"
                material="rim"/>
          <site name="fl_spring_seat_lower" pos="0 -0.12 -0.15"/>
          <body name="fl_wheel" pos="0 0 0">
            <joint name="fl_bush"/>
            <inertial pos="0 0 0" mass="40" diaginertia="1e-6 1e-6 1e-6"/>
            <geom name="fl_bush" type="cylinder" size="0.035 0.03" euler="1.5708 0 0"
                  pos="0 -0.12 -0.25" material="rubber_mount"/>
            <geom name="fl_tire" type="cylinder" size="0.3 0.1" euler="1.5708 0 0" pos="0 0 -0.25"
                  material="rubber"/>
            <geom name="fl_rim" type="cylinder" size="0.2 0.105" euler="1.5708 0 0"
                  pos="0 0 -0.25" material="rim"/>
            <site name="fl_wheel_center" pos="0 0 -0.25"/>
          </body>
        </body>
      </body>

      <!-- front right corner -->
      <!-- The parts do not turn with the body in a car (the wheel spins
           free, the strut is guided): no rotational inertia to speak of. -->
      <body name="fr_piston" pos="1.08 -0.79 0">
        <joint name="fr_mount"/>
        <inertial pos="0 0 0" mass="1.0" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="fr_rod" type="capsule" fromto="0 0.12 0.15 0 0.12 -0.12" size="0.012"
              material="chrome"/>
        <geom name="fr_top_mount" type="cylinder" size="0.05 0.02" pos="0 0.12 0.15"
              material="rubber_mount"/>
        <site name="fr_spring_seat_upper" pos="0 0.12 0.13"/>
        <body name="fr_tube" pos="0 0 0">
          <joint name="fr_stroke"/>
          <inertial pos="0 0 0" mass="2.5" diaginertia="1e-6 1e-6 1e-6"/>
          <geom name="fr_tube" type="capsule" fromto="0 0.12 -0.1 0 0.12 -0.25" size="0.03"
                material="tube"/>
          <geom name="fr_orifice_zone" type="cylinder" size="0.038 0.025" pos="0 0.12 -0.12"
                rgba="0.2 0.8 0.3 1"/>
          <geom name="fr_spring_seat" type="cylinder" size="0.08 0.006" pos="0 0.12 -0.15"
                material="rim"/>
          <site name="fr_spring_seat_lower" pos="0 0.12 -0.15"/>
          <body name="fr_wheel" pos="0 0 0">
            <joint name="fr_bush"/>
            <inertial pos="0 0 0" mass="40" diaginertia="1e-6 1e-6 1e-6"/>
            <geom name="fr_bush" type="cylinder" size="0.035 0.03" euler="1.5708 0 0"
                  pos="0 0.12 -0.25" material="rubber_mount"/>
            <geom name="fr_tire" type="cylinder" size="0.3 0.1" euler="1.5708 0 0" pos="0 0 -0.25"
                  material="rubber"/>
            <geom name="fr_rim" type="cylinder" size="0.2 0.105" euler="1.5708 0 0"
                  pos="0 0 -0.25" material="rim"/>
            <site name="fr_wheel_center" pos="0 0 -0.25"/>
          </body>
        </body>
      </body>

      <!-- rear left corner -->
      <!-- The parts do not turn with the body in a car (the wheel spins
           free, the strut is guided): no rotational inertia to speak of. -->
      <body name="rl_piston" pos="-1.62 0.78 0">
        <joint name="rl_mount"/>
        <inertial pos="0 0 0" mass="1.0" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="rl_rod" type="capsule" fromto="0 -0.12 0.15 0 -0.12 -0.12" size="0.012"
              material="chrome"/>
        <geom name="rl_top_mount" type="cylinder" size="0.05 0.02" pos="0 -0.12 0.15"
              material="rubber_mount"/>
        <site name="rl_spring_seat_upper" pos="0 -0.12 0.13"/>
        <body name="rl_tube" pos="0 0 0">
          <joint name="rl_stroke"/>
          <inertial pos="0 0 0" mass="2.5" diaginertia="1e-6 1e-6 1e-6"/>
          <geom name="rl_tube" type="capsule" fromto="0 -0.12 -0.1 0 -0.12 -0.25" size="0.03"
                material="tube"/>
          <geom name="rl_orifice_zone" type="cylinder" size="0.038 0.025" pos="0 -0.12 -0.12"
                rgba="0.2 0.8 0.3 1"/>
          <geom name="rl_spring_seat" type="cylinder" size="0.08 0.006" pos="0 -0.12 -0.15"
                material="rim"/>
          <site name="rl_spring_seat_lower" pos="0 -0.12 -0.15"/>
          <body name="rl_wheel" pos="0 0 0">
            <joint name="rl_bush"/>
            <inertial pos="0 0 0" mass="35" diaginertia="1e-6 1e-6 1e-6"/>
            <geom name="rl_bush" type="cylinder" size="0.035 0.03" euler="1.5708 0 0"
                  pos="0 -0.12 -0.25" material="rubber_mount"/>
            <geom name="rl_tire" type="cylinder" size="0.3 0.1" euler="1.5708 0 0" pos="0 0 -0.25"
                  material="rubber"/>
            <geom name="rl_rim" type="cylinder" size="0.2 0.105" euler="1.5708 0 0"
                  pos="0 0 -0.25" material="rim"/>
            <site name="rl_wheel_center" pos="0 0 -0.25"/>
          </body>
        </body>
      </body>

      <!-- rear right corner -->
      <!-- The parts do not turn with the body in a car (the wheel spins
           free, the strut is guided): no rotational inertia to speak of. -->
      <body name="rr_piston" pos="-1.62 -0.78 0">
        <joint name="rr_mount"/>
        <inertial pos="0 0 0" mass="1.0" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="rr_rod" type="capsule" fromto="0 0.12 0.15 0 0.12 -0.12" size="0.012"
              material="chrome"/>
        <geom name="rr_top_mount" type="cylinder" size="0.05 0.02" pos="0 0.12 0.15"
              material="rubber_mount"/>
        <site name="rr_spring_seat_upper" pos="0 0.12 0.13"/>
        <body name="rr_tube" pos="0 0 0">
          <joint name="rr_stroke"/>
          <inertial pos="0 0 0" mass="2.5" diaginertia="1e-6 1e-6 1e-6"/>
          <geom name="rr_tube" type="capsule" fromto="0 0.12 -0.1 0 0.12 -0.25" size="0.03"
                material="tube"/>
          <geom name="rr_orifice_zone" type="cylinder" size="0.038 0.025" pos="0 0.12 -0.12"
                rgba="0.2 0.8 0.3 1"/>
          <geom name="rr_spring_seat" type="cylinder" size="0.08 0.006" pos="0 0.12 -0.15"
                material="rim"/>
          <site name="rr_spring_seat_lower" pos="0 0.12 -0.15"/>
          <body name="rr_wheel" pos="0 0 0">
            <joint name="rr_bush"/>
            <inertial pos="0 0 0" mass="35" diaginertia="1e-6 1e-6 1e-6"/>
            <geom name="rr_bush" type="cylinder" size="0.035 0.03" euler="1.5708 0 0"
                  pos="0 0.12 -0.25" material="rubber_mount"/>
            <geom name="rr_tire" type="cylinder" size="0.3 0.1" euler="1.5708 0 0" pos="0 0 -0.25"
                  material="rubber"/>
            <geom name="rr_rim" type="cylinder" size="0.2 0.105" euler="1.5708 0 0"
                  pos="0 0 -0.25" material="rim"/>
            <site name="rr_wheel_center" pos="0 0 -0.25"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- front left -->
    <fixed name="fl_bush" class="full_car" stiffness="1.5e6" damping="1000">
      <joint joint="fl_bush" coef="1"/>
    </fixed>
    <fixed name="fl_spring" class="full_car" stiffness="25000">
      <joint joint="fl_stroke" coef="1"/>
      <joint joint="fl_mount" coef="1"/>
    </fixed>
    <fixed name="fl_washer_upper" class="full_car" stiffness="6e5" damping="300">
      <joint joint="fl_mount" coef="-1"/>
    </fixed>
    <fixed name="fl_washer_lower" class="full_car" stiffness="6e5" damping="300">
      <joint joint="fl_mount" coef="-1"/>
    </fixed>
    <fixed name="fl_tire" class="full_car">
      <joint joint="heave" coef="1"/>
      <joint joint="pitch" coef="-1.08"/>
      <joint joint="roll" coef="0.79"/>
      <joint joint="fl_mount" coef="-1"/>
      <joint joint="fl_stroke" coef="-1"/>
      <joint joint="fl_bush" coef="-1"/>
    </fixed>
    <spatial name="fl_coil" class="spring_coil">
      <site site="fl_spring_seat_lower"/>
      <site site="fl_spring_seat_upper"/>
    </spatial>
    <!-- front right -->
    <fixed name="fr_bush" class="full_car" stiffness="1.5e6" damping="1000">
      <joint joint="fr_bush" coef="1"/>
    </fixed>
    <fixed name="fr_spring" class="full_car" stiffness="25000">
      <joint joint="fr_stroke" coef="1"/>
      <joint joint="fr_mount" coef="1"/>
    </fixed>
    <fixed name="fr_washer_upper" class="full_car" stiffness="6e5" damping="300">
      <joint joint="fr_mount" coef="-1"/>
    </fixed>
    <fixed name="fr_washer_lower" class="full_car" stiffness="6e5" damping="300">
      <joint joint="fr_mount" coef="-1"/>
    </fixed>
    <fixed name="fr_tire" class="full_car">
      <joint joint="heave" coef="1"/>
      <joint joint="pitch" coef="-1.08"/>
      <joint joint="roll" coef="-0.79"/>
      <joint joint="fr_mount" coef="-1"/>
      <joint joint="fr_stroke" coef="-1"/>
      <joint joint="fr_bush" coef="-1"/>
    </fixed>
    <spatial name="fr_coil" class="spring_coil">
      <site site="fr_spring_seat_lower"/>
      <site site="fr_spring_seat_upper"/>
    </spatial>
    <!-- rear left -->
    <fixed name="rl_bush" class="full_car" stiffness="1.5e6" damping="1000">
      <joint joint="rl_bush" coef="1"/>
    </fixed>
    <fixed name="rl_spring" class="full_car" stiffness="22000">
      <joint joint="rl_stroke" coef="1"/>
      <joint joint="rl_mount" coef="1"/>
    </fixed>
    <fixed name="rl_washer_upper" class="full_car" stiffness="6e5" damping="300">
      <joint joint="rl_mount" coef="-1"/>
    </fixed>
    <fixed name="rl_washer_lower" class="full_car" stiffness="6e5" damping="300">
      <joint joint="rl_mount" coef="-1"/>
    </fixed>
    <fixed name="rl_tire" class="full_car">
      <joint joint="heave" coef="1"/>
      <joint joint="pitch" coef="1.62"/>
      <joint joint="roll" coef="0.78"/>
      <joint joint="rl_mount" coef="-1"/>
      <joint joint="rl_stroke" coef="-1"/>
      <joint joint="rl_bush" coef="-1"/>
    </fixed>
    <spatial name="rl_coil" class="spring_coil">
      <site site="rl_spring_seat_lower"/>
      <site site="rl_spring_seat_upper"/>
    </spatial>
    <!-- rear right -->
    <fixed name="rr_bush" class="full_car" stiffness="1.5e6" damping="1000">
      <joint joint="rr_bush" coef="1"/>
    </fixed>
    <fixed name="rr_spring" class="full_car" stiffness="22000">
      <joint joint="rr_stroke" coef="1"/>
      <joint joint="rr_mount" coef="1"/>
    </fixed>
    <fixed name="rr_washer_upper" class="full_car" stiffness="6e5" damping="300">
      <joint joint="rr_mount" coef="-1"/>
    </fixed>
    <fixed name="rr_washer_lower" class="full_car" stiffness="6e5" damping="300">
      <joint joint="rr_mount" coef="-1"/>
    </fixed>
    <fixed name="rr_tire" class="full_car">
      <joint joint="heave" coef="1"/>
      <joint joint="pitch" coef="1.62"/>
      <joint joint="roll" coef="-0.78"/>
      <joint joint="rr_mount" coef="-1"/>
      <joint joint="rr_stroke" coef="-1"/>
      <joint joint="rr_bush" coef="-1"/>
    </fixed>
    <spatial name="rr_coil" class="spring_coil">
      <site site="rr_spring_seat_lower"/>
      <site site="rr_spring_seat_upper"/>
    </spatial>
    <!-- front anti-roll bar: left minus right suspension deflection -->
    <fixed name="arb_front" class="full_car" stiffness="8012">
      <joint joint="fl_mount" coef="1"/>
      <joint joint="fl_stroke" coef="1"/>
      <joint joint="fl_bush" coef="1"/>
      <joint joint="fr_mount" coef="-1"/>
      <joint joint="fr_stroke" coef="-1"/>
      <joint joint="fr_bush" coef="-1"/>
    </fixed>
    <!-- rear anti-roll bar: left minus right suspension deflection -->
    <fixed name="arb_rear" class="full_car" stiffness="3287">
      <joint joint="rl_mount" coef="1"/>
      <joint joint="rl_stroke" coef="1"/>
      <joint joint="rl_bush" coef="1"/>
      <joint joint="rr_mount" coef="-1"/>
      <joint joint="rr_stroke" coef="-1"/>
      <joint joint="rr_bush" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- <c>_damper: MuJoCo's engine plugin dssa.damper on the stroke joint.
         The tire against the road under that wheel, set each step while in
         contact: force = ctrl[<c>_tire] + ctrl[<c>_tire_stiffness] * length
         + ctrl[<c>_tire_damping] * velocity of the tendon <c>_tire (the
         damping term is integrated implicitly). -->
    <plugin name="fl_damper" class="dssa_damper" plugin="dssa.damper" instance="fl_damper"
            joint="fl_stroke"/>
    <general name="fl_tire" class="full_car" tendon="fl_tire" biastype="none"/>
    <general name="fl_tire_stiffness" class="full_car" tendon="fl_tire" biastype="none"
             gaintype="affine" gainprm="0 1 0"/>
    <general name="fl_tire_damping" class="full_car" tendon="fl_tire" biastype="none"
             gaintype="affine" gainprm="0 0 1"/>
    <plugin name="fr_damper" class="dssa_damper" plugin="dssa.damper" instance="fr_damper"
            joint="fr_stroke"/>
    <general name="fr_tire" class="full_car" tendon="fr_tire" biastype="none"/>
    <general name="fr_tire_stiffness" class="full_car" tendon="fr_tire" biastype="none"
             gaintype="affine" gainprm="0 1 0"/>
    <general name="fr_tire_damping" class="full_car" tendon="fr_tire" biastype="none"
             gaintype="affine" gainprm="0 0 1"/>
    <plugin name="rl_damper" class="dssa_damper" plugin="dssa.damper" instance="rl_damper"
            joint="rl_stroke"/>
    <general name="rl_tire" class="full_car" tendon="rl_tire" biastype="none"/>
    <general name="rl_tire_stiffness" class="full_car" tendon="rl_tire" biastype="none"
             gaintype="affine" gainprm="0 1 0"/>
    <general name="rl_tire_damping" class="full_car" tendon="rl_tire" biastype="none"
             gaintype="affine" gainprm="0 0 1"/>
    <plugin name="rr_damper" class="dssa_damper" plugin="dssa.damper" instance="rr_damper"
            joint="rr_stroke"/>
    <general name="rr_tire" class="full_car" tendon="rr_tire" biastype="none"/>
    <general name="rr_tire_stiffness" class="full_car" tendon="rr_tire" biastype="none"
             gaintype="affine" gainprm="0 1 0"/>
    <general name="rr_tire_damping" class="full_car" tendon="rr_tire" biastype="none"
             gaintype="affine" gainprm="0 0 1"/>
  </actuator>

  <sensor>
    <accelerometer name="body_acc" site="body_imu"/>
    <accelerometer name="driver_acc" site="driver_seat"/>
    <jointpos name="body_pitch" joint="pitch"/>
    <jointpos name="body_roll" joint="roll"/>
    <jointpos name="fl_damper_stroke" joint="fl_stroke"/>
    <jointvel name="fl_damper_vel" joint="fl_stroke"/>
    <actuatorfrc name="fl_damper_force" actuator="fl_damper"/>
    <actuatorfrc name="fl_tire_force" actuator="fl_tire"/>
    <jointpos name="fr_damper_stroke" joint="fr_stroke"/>
    <jointvel name="fr_damper_vel" joint="fr_stroke"/>
    <actuatorfrc name="fr_damper_force" actuator="fr_damper"/>
    <actuatorfrc name="fr_tire_force" actuator="fr_tire"/>
    <jointpos name="rl_damper_stroke" joint="rl_stroke"/>
    <jointvel name="rl_damper_vel" joint="rl_stroke"/>
    <actuatorfrc name="rl_damper_force" actuator="rl_damper"/>
    <actuatorfrc name="rl_tire_force" actuator="rl_tire"/>
    <jointpos name="rr_damper_stroke" joint="rr_stroke"/>
    <jointvel name="rr_damper_vel" joint="rr_stroke"/>
    <actuatorfrc name="rr_damper_force" actuator="rr_damper"/>
    <actuatorfrc name="rr_tire_force" actuator="rr_tire"/>
  </sensor>

  <keyframe>
    <key name="static" qpos="0 0 0  0 0 0  0 0 0  0 0 0  0 0 0"
         mpos="1.08 0.79 0  1.08 -0.79 0  -1.62 0.78 0  -1.62 -0.78 0"/>
  </keyframe>
</mujoco>
