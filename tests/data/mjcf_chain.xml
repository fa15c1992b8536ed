<!-- A small hand-written MJCF arm for the tests of its toolbox model and collision geometry
     (vqtam.robot.plants.mujoco.file_robot, file_geoms): every geom kind, joints off the body
     origin on tilted axes, a reference angle, fixed bodies folded into their jointed parent, an
     unnamed body, visual geoms that do not collide, and a floor plane in the world. -->
<mujoco model="chain3">
  <compiler angle="degree"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <default>
    <geom density="800"/>
    <default class="visual"><geom contype="0" conaffinity="0" group="2"/></default>
  </default>
  <asset>
    <mesh name="wedge" scale="1 1 1.5"
          vertex="0 0 0  0.12 0 0  0 0.08 0  0.12 0.08 0  0 0 0.1  0 0.08 0.1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.05"/>
    <body name="pedestal" pos="0 0 0.1">
      <geom name="plinth" type="box" size="0.12 0.1 0.1"/>
      <body name="column" pos="0 0 0.1" euler="0 0 30">
        <geom name="post" type="cylinder" size="0.05 0.1" pos="0 0 0.1"/>
        <body name="upper" pos="0 0 0.2" euler="10 0 0">
          <joint name="yaw" type="hinge" axis="0 0.2 1" pos="0.01 0 0.02" range="-150 150"
                 ref="15"/>
          <geom name="hub" type="sphere" size="0.06"/>
          <geom name="arm" type="capsule" fromto="0 0 0.02 0.3 0 0.1" size="0.04"/>
          <geom name="arm_look" class="visual" type="box" size="0.2 0.2 0.2"/>
          <body name="bracket" pos="0.3 0 0.1" euler="0 20 0">
            <geom name="lump" type="ellipsoid" size="0.05 0.03 0.07"/>
          </body>
          <body name="fore" pos="0.32 0 0.12">
            <joint name="pitch" type="hinge" axis="0 1 0.3" pos="0 0.02 0" range="-100 100"/>
            <geom name="wedge" type="mesh" mesh="wedge" pos="0.02 0 0" euler="0 0 40"/>
            <geom name="rod" type="cylinder" fromto="0 0 0 0.25 0.05 0" size="0.025"/>
            <body pos="0.25 0.05 0">
              <joint name="roll" type="hinge" axis="1 0 0" range="-170 170"/>
              <geom name="hand" type="box" size="0.04 0.03 0.06" pos="0.05 0 0"
                    quat="0.9 0.1 0.3 0.2"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="yaw" forcelimited="true" forcerange="-40 40"/>
    <motor joint="pitch" forcelimited="true" forcerange="-30 30"/>
    <motor joint="roll" forcelimited="true" forcerange="-10 10"/>
  </actuator>
</mujoco>
