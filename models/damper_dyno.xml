<!--
  Damper test bench (seed section G, Fig. 7), dssa_mujoco.

  Bodies:
    actuator  the hydraulic actuator's ram, on a vertical slide joint whose
              position the test programme prescribes (the stroke)
    tube      damper tube, bolted to the ram (no joint of its own)
    load_cell fixed to the frame above the damper
    rod       piston rod and piston, bolted to the load cell

  The damper force acts on the tendon `damper` (the stroke: rod relative to
  tube) through the actuator of the same name, as in the quarter car. The
  force sensor `load_cell` reads the force between the rod and the load
  cell; with the rod's weight tared it is the damper force, tension
  positive, as a dyno reports it.

  Units SI. z up. Stroke positive in extension (ram moving down).
-->
<mujoco model="damper_dyno">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0002" integrator="implicitfast" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <material name="frame" rgba="0.3 0.3 0.33 1"/>
    <material name="tube" rgba="0.15 0.35 0.75 1"/>
    <material name="chrome" rgba="0.85 0.85 0.88 1" reflectance="0.3"/>
    <material name="cell" rgba="0.85 0.55 0.1 1"/>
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
    <default class="dyno">
      <joint type="slide" axis="0 0 1"/>
      <geom contype="0" conaffinity="0" group="2"/>
      <site group="4" size="0.01"/>
      <general gaintype="fixed" gainprm="1" biastype="affine" biasprm="0 0 0"/>
      <!-- The damper: a dssa.damper plugin actuator whose ctrl carries the damper's
           implicit tangent to MuJoCo's implicit integrator. -->
      <default class="dssa_damper">
        <general gaintype="affine" gainprm="0 0 1" biastype="none"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 -1.5 2" dir="0 0.6 -1" directional="true"/>
    <camera name="side" pos="0 -1.6 0.55" xyaxes="1 0 0 0 0 1"/>
    <geom name="frame_base" class="dyno" type="box" size="0.25 0.2 0.03" pos="0 0 -0.03" material="frame"/>
    <geom name="frame_left" class="dyno" type="box" size="0.02 0.05 0.5" pos="-0.22 0 0.5" material="frame"/>
    <geom name="frame_right" class="dyno" type="box" size="0.02 0.05 0.5" pos="0.22 0 0.5" material="frame"/>
    <geom name="crosshead" class="dyno" type="box" size="0.24 0.06 0.03" pos="0 0 1.0" material="frame"/>

    <body name="actuator" pos="0 0 0.1" childclass="dyno">
      <joint name="stroke_z"/>
      <inertial pos="0 0 0" mass="5" diaginertia="0.1 0.1 0.1"/>
      <geom name="ram" type="cylinder" size="0.04 0.05" pos="0 0 -0.05" material="frame"/>
      <body name="tube" pos="0 0 0">
        <inertial pos="0 0 0.2" mass="2.5" diaginertia="0.03 0.03 0.001"/>
        <geom name="tube" type="capsule" fromto="0 0 0.02 0 0 0.42" size="0.03" material="tube"/>
        <geom name="orifice_zone" type="cylinder" size="0.032 0.007" pos="0 0 0.3"
              rgba="0.2 0.8 0.3 1"/>
      </body>
    </body>

    <body name="load_cell" pos="0 0 0.94" childclass="dyno">
      <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
      <geom name="load_cell" type="cylinder" size="0.04 0.025" material="cell"/>
      <body name="rod" pos="0 0 -0.025">
        <joint name="rod_z"/>
        <inertial pos="0 0 -0.2" mass="1" diaginertia="0.01 0.01 0.0001"/>
        <geom name="rod" type="capsule" fromto="0 0 0 0 0 -0.38" size="0.01" material="chrome"/>
        <geom name="piston" type="cylinder" size="0.026 0.01" pos="0 0 -0.38" material="chrome"/>
        <site name="load_cell" pos="0 0 0"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="damper" class="dyno">
      <joint joint="rod_z" coef="1"/>
      <joint joint="stroke_z" coef="-1"/>
    </fixed>
  </tendon>

  <equality>
    <!-- The rod is bolted to the load cell: its joint is locked; the
         constraint force on it is what the load cell measures. -->
    <joint name="rod_fixed" joint1="rod_z" polycoef="0 0 0 0 0"/>
  </equality>

  <actuator>
    <!-- The damper, MuJoCo's engine plugin dssa.damper on the stroke. -->
    <plugin name="damper" class="dssa_damper" plugin="dssa.damper" instance="damper" tendon="damper"/>
  </actuator>

  <sensor>
    <jointactuatorfrc name="damper_on_rod" joint="rod_z"/>
    <tendonpos name="damper_stroke" tendon="damper"/>
    <tendonvel name="damper_vel" tendon="damper"/>
  </sensor>
</mujoco>
