<!--
  Two corners of an axle that carry their dampers: a model file of a user's own
  (not one of the dssa_mujoco scenarios).

  chassis   half of a 1600 kg car's body on the axle: heave (slide) and roll
            (hinge) relative to the world
  wheels    left and right, each on a suspension slide joint relative to the
            chassis, axis down: the joint coordinate is the damper's stroke,
            positive in extension (wheel moving down, away from the body)
  tires     sphere geoms on the ground plane (MuJoCo's soft contact is the
            tire's stiffness)
  springs   the suspension joints' stiffness; springref preloads them so the
            pose written here carries the chassis' weight
  dampers   damper_left (the DSSA) and damper_right (a passive twin tube) on
            the suspension joints: MuJoCo's engine plugin dssa.damper

  Each stroke is one joint between the chassis and its wheel, so it lies on
  one kinematic chain and MuJoCo's implicit step sees its rate (docs/plugin.md).
  Units SI, z up.
-->
<mujoco model="two_corner">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <!-- The dampers: MuJoCo's engine plugin dssa.damper, one instance per corner
       (loaded by `import dssa_mujoco`, or mujoco.mj_loadPluginLibrary with
       dssa_mujoco.plugin_library()). -->
  <extension>
    <plugin plugin="dssa.damper">
      <instance name="left">
        <config key="mode" value="dssa"/>
      </instance>
      <instance name="right">
        <config key="mode" value="passive"/>
      </instance>
    </plugin>
  </extension>

  <default>
    <!-- The damper's ctrl carries its implicit tangent to implicitfast. -->
    <default class="dssa_damper">
      <general gaintype="affine" gainprm="0 0 1"/>
    </default>
    <default class="suspension">
      <joint type="slide" axis="0 0 -1" stiffness="40000" springref="0.0883" range="-0.12 0.1"/>
    </default>
    <default class="tire">
      <geom type="sphere" size="0.3" rgba="0.1 0.1 0.1 1" solref="0.015 0.3" condim="1"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 -3 4" dir="0 0.6 -1" directional="true"/>
    <geom name="ground" type="plane" size="10 10 0.1" rgba="0.35 0.35 0.37 1"/>
    <camera name="front" pos="0 -4 1.2" xyaxes="1 0 0 0 0.2 1"/>

    <body name="chassis" pos="0 0 0.75">
      <joint name="heave" type="slide" axis="0 0 1"/>
      <joint name="roll" type="hinge" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="720" diaginertia="60 40 80"/>
      <geom name="body" type="box" size="0.6 0.8 0.12" rgba="0.75 0.12 0.1 1"
            contype="0" conaffinity="0"/>

      <body name="wheel_left" pos="0 0.75 -0.45">
        <joint name="suspension_left" class="suspension"/>
        <inertial pos="0 0 0" mass="40" diaginertia="1.2 1.8 1.2"/>
        <geom name="tire_left" class="tire"/>
      </body>
      <body name="wheel_right" pos="0 -0.75 -0.45">
        <joint name="suspension_right" class="suspension"/>
        <inertial pos="0 0 0" mass="40" diaginertia="1.2 1.8 1.2"/>
        <geom name="tire_right" class="tire"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <plugin name="damper_left" class="dssa_damper" plugin="dssa.damper" instance="left"
            joint="suspension_left"/>
    <plugin name="damper_right" class="dssa_damper" plugin="dssa.damper" instance="right"
            joint="suspension_right"/>
  </actuator>
</mujoco>
