<!--
  A half car of a user's own on the virtual post rig of dssa_mujoco
  (kind = "mjcf"): a model the project does not ship as a vehicle kind.

  body     one side of a 1400 kg car's body (700 kg; the left front and left
           rear corners), heave (slide) and pitch (hinge) relative to the world
  wheels   front and rear, each on a suspension slide joint relative to the
           body, axis down: the joint coordinate is the damper's stroke,
           positive in extension (wheel moving down, away from the body)
  tires    spatial tendons from each wheel's hub to the post under it, with
           stiffness: a linear spring that also pulls (the run says where a
           tire would have lifted: its load goes negative)
  posts    mocap bodies under the wheels; the post rig moves them by the road
  springs  the suspension joints' stiffness (free length at springref = 0);
           dssa_mujoco solves the static pose, so none is preloaded here
  dampers  front_damper and rear_damper on the suspension joints: MuJoCo's
           engine plugin dssa.damper (the scenario's [damper] table overrides
           the configuration declared here)

  Front axle 1.2 m ahead of the centre of mass, rear 1.5 m behind (wheelbase
  2.7 m); the seat 0.3 m behind the centre of mass.  Units SI, z up, x forward.
-->
<mujoco model="half_car">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.95 0.95 0.97"
             width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.32 0.34" rgb2="0.26 0.26 0.28"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="6 6"/>
  </asset>

  <extension>
    <plugin plugin="dssa.damper">
      <instance name="front">
        <config key="mode" value="linear"/>
      </instance>
      <instance name="rear">
        <config key="mode" value="linear"/>
      </instance>
    </plugin>
  </extension>

  <default>
    <!-- The damper's ctrl carries its implicit tangent to implicitfast. -->
    <default class="dssa_damper">
      <general gaintype="affine" gainprm="0 0 1"/>
    </default>
    <default class="suspension">
      <joint type="slide" axis="0 0 -1"/>
    </default>
    <default class="tire">
      <!-- A 205/55 R16 tire's radial stiffness, 220 kN/m; free length 0.3 m. -->
      <tendon stiffness="220000" springlength="0.3" width="0.02" rgba="0.1 0.1 0.1 1"/>
    </default>
    <default class="post">
      <geom type="box" size="0.2 0.15 0.02" pos="0 0 -0.02" rgba="0.5 0.5 0.55 1"
            contype="0" conaffinity="0"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 -3 4" dir="0 0.6 -0.8"/>
    <geom name="floor" type="plane" size="4 2 0.1" pos="0 0 -0.04" material="floor"
          contype="0" conaffinity="0"/>
    <body name="front_post" mocap="true" pos="1.2 0 0">
      <geom class="post"/>
      <site name="front_patch" size="0.01"/>
    </body>
    <body name="rear_post" mocap="true" pos="-1.5 0 0">
      <geom class="post"/>
      <site name="rear_patch" size="0.01"/>
    </body>
    <body name="body" pos="0 0 0.6">
      <joint name="heave" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      <!-- 700 kg, pitch inertia 1100 kg m^2 (half of a 2200 kg m^2 car). -->
      <inertial pos="0 0 0" mass="700" diaginertia="150 1100 1100"/>
      <geom type="box" size="1.9 0.4 0.12" pos="0 0 0.2" contype="0" conaffinity="0"
            rgba="0.75 0.12 0.1 1"/>
      <site name="seat" pos="-0.3 0 0.35" size="0.03"/>
      <body name="front_wheel" pos="1.2 0 -0.3">
        <joint name="front_susp" class="suspension" stiffness="25000"/>
        <inertial pos="0 0 0" mass="40" diaginertia="1 1 1"/>
        <geom type="cylinder" size="0.3 0.1" euler="1.5708 0 0" contype="0" conaffinity="0"
              rgba="0.15 0.15 0.15 1"/>
        <site name="front_hub" size="0.02"/>
      </body>
      <body name="rear_wheel" pos="-1.5 0 -0.3">
        <joint name="rear_susp" class="suspension" stiffness="22000"/>
        <inertial pos="0 0 0" mass="35" diaginertia="1 1 1"/>
        <geom type="cylinder" size="0.3 0.1" euler="1.5708 0 0" contype="0" conaffinity="0"
              rgba="0.15 0.15 0.15 1"/>
        <site name="rear_hub" size="0.02"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <spatial name="front_tire" class="tire">
      <site site="front_hub"/>
      <site site="front_patch"/>
    </spatial>
    <spatial name="rear_tire" class="tire">
      <site site="rear_hub"/>
      <site site="rear_patch"/>
    </spatial>
  </tendon>

  <actuator>
    <plugin name="front_damper" plugin="dssa.damper" instance="front" joint="front_susp"
            class="dssa_damper"/>
    <plugin name="rear_damper" plugin="dssa.damper" instance="rear" joint="rear_susp"
            class="dssa_damper"/>
  </actuator>
</mujoco>
