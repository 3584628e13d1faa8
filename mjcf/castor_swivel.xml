<!--
  Swivel castor (castor = "swivel"): a fork on a passive vertical hinge whose wheel
  trails the swivel axis, for realism.  build_spec() attaches the body "fork" of this
  file with the prefix "castor_" (bodies castor_fork, castor_wheel; joints castor_swivel,
  castor_spin) at the chassis site "castor_mount" (replacing the ball castor) and reduces the
  chassis inertial so that chassis + castor keep the paper's platform mass, COM P and
  yaw inertia I_p.  The numbers are modelling choices (the paper gives none); see
  mjcf/README.md.  The origin of "fork" is on the swivel axis at floor level, which is
  where castor_mount sits; the castor wheel centre is 0.04 m above it.
-->
<mujoco model="castor_swivel">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="swivel">
      <joint type="hinge" damping="0.002" armature="0.0001"/>
      <geom contype="1" conaffinity="1" condim="3" friction="1 0.005 0.0001" density="0" mass="0"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="fork" childclass="swivel">
      <!-- fork: 0.2 kg; its COM halfway between the swivel axis and the castor axle -->
      <inertial pos="-0.015 0 0.06" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
      <joint name="swivel" axis="0 0 1"/>
      <geom name="fork" class="visual" type="box" pos="-0.015 0 0.07" size="0.025 0.03 0.01"
            rgba="0.6 0.6 0.6 1"/>
      <!-- trail 0.03 m; castor wheel radius 0.04 m, mass 0.15 kg -->
      <body name="wheel" pos="-0.03 0 0.04">
        <inertial pos="0 0 0" mass="0.15" diaginertia="7e-5 1.2e-4 7e-5"/>
        <joint name="spin" axis="0 1 0"/>
        <geom name="wheel_collision" type="sphere" size="0.04" group="3" priority="1" solref="0.005 1"
              solimp="0.99 0.99 0.001 0.5 2"/>
        <geom name="wheel_visual" class="visual" type="cylinder" size="0.04 0.012" zaxis="0 1 0"
              rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
