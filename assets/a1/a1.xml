<!--
  Unitree A1 for semloco, written from the published parameters listed in README.md
  (Unitree a1_description URDF and MuJoCo Menagerie unitree_a1 facts; see the table there).
  Primitive collision geometry only: a box trunk, cylinder hips, capsule thighs and calves,
  sphere feet. Motors are plain torque actuators; MujocoRobot applies the A1 motor law
  tau = kp (q_des - q) + kd (dq_des - dq) + tau_ff itself at every physics step.
  Names follow the Unitree convention and are the contract listed in README.md.
-->
<mujoco model="a1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.00125" integrator="implicitfast" cone="pyramidal"/>

  <default>
    <default class="a1">
      <geom contype="1" conaffinity="1" friction="0.8 0.02 0.01" condim="3"/>
      <joint damping="2" armature="0.01" frictionloss="0.2"/>
      <default class="abduction">
        <joint axis="1 0 0" damping="1" range="-0.802 0.802"/>
      </default>
      <default class="hip">
        <joint axis="0 1 0" range="-1.05 4.19"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-2.70 -0.916"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.02" friction="0.8 0.02 0.01" condim="3" priority="1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.32" childclass="a1">
      <freejoint name="root"/>
      <inertial pos="0 0.0041 -0.0005" mass="4.713" diaginertia="0.01585 0.0378 0.04565"/>
      <geom name="trunk_collision" type="box" size="0.1335 0.097 0.057"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <camera name="front_camera" pos="0.27 0 0.03" xyaxes="0 -1 0 0.0872 0 0.9962" fovy="56.5"/>

      <body name="FR_hip" pos="0.183 -0.047 0">
        <inertial pos="-0.003311 -0.000635 0.000031" mass="0.696" diaginertia="0.000469 0.000807 0.000553"/>
        <joint name="FR_hip_joint" class="abduction"/>
        <geom name="FR_hip_collision" type="cylinder" size="0.046 0.02" pos="0 -0.045 0" zaxis="0 1 0"/>
        <body name="FR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013" diaginertia="0.005529 0.005139 0.001367"/>
          <joint name="FR_thigh_joint" class="hip"/>
          <geom name="FR_thigh_collision" type="capsule" size="0.022" fromto="0 0 -0.03 0 0 -0.17"/>
          <body name="FR_calf" pos="0 0 -0.2">
            <inertial pos="0.006435 0 -0.107388" mass="0.166" diaginertia="0.002997 0.003014 0.000032"/>
            <joint name="FR_calf_joint" class="knee"/>
            <geom name="FR_calf_collision" type="capsule" size="0.012" fromto="0 0 -0.02 0 0 -0.16"/>
            <body name="FR_foot" pos="0 0 -0.2">
              <inertial pos="0 0 0" mass="0.06" diaginertia="9.6e-06 9.6e-06 9.6e-06"/>
              <geom name="FR_foot_collision" class="foot"/>
              <site name="FR_foot_site" size="0.025"/>
            </body>
          </body>
        </body>
      </body>

      <body name="FL_hip" pos="0.183 0.047 0">
        <inertial pos="-0.003311 0.000635 0.000031" mass="0.696" diaginertia="0.000469 0.000807 0.000553"/>
        <joint name="FL_hip_joint" class="abduction"/>
        <geom name="FL_hip_collision" type="cylinder" size="0.046 0.02" pos="0 0.045 0" zaxis="0 1 0"/>
        <body name="FL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013" diaginertia="0.005529 0.005139 0.001367"/>
          <joint name="FL_thigh_joint" class="hip"/>
          <geom name="FL_thigh_collision" type="capsule" size="0.022" fromto="0 0 -0.03 0 0 -0.17"/>
          <body name="FL_calf" pos="0 0 -0.2">
            <inertial pos="0.006435 0 -0.107388" mass="0.166" diaginertia="0.002997 0.003014 0.000032"/>
            <joint name="FL_calf_joint" class="knee"/>
            <geom name="FL_calf_collision" type="capsule" size="0.012" fromto="0 0 -0.02 0 0 -0.16"/>
            <body name="FL_foot" pos="0 0 -0.2">
              <inertial pos="0 0 0" mass="0.06" diaginertia="9.6e-06 9.6e-06 9.6e-06"/>
              <geom name="FL_foot_collision" class="foot"/>
              <site name="FL_foot_site" size="0.025"/>
            </body>
          </body>
        </body>
      </body>

      <body name="RR_hip" pos="-0.183 -0.047 0">
        <inertial pos="0.003311 -0.000635 0.000031" mass="0.696" diaginertia="0.000469 0.000807 0.000553"/>
        <joint name="RR_hip_joint" class="abduction"/>
        <geom name="RR_hip_collision" type="cylinder" size="0.046 0.02" pos="0 -0.045 0" zaxis="0 1 0"/>
        <body name="RR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013" diaginertia="0.005529 0.005139 0.001367"/>
          <joint name="RR_thigh_joint" class="hip"/>
          <geom name="RR_thigh_collision" type="capsule" size="0.022" fromto="0 0 -0.03 0 0 -0.17"/>
          <body name="RR_calf" pos="0 0 -0.2">
            <inertial pos="0.006435 0 -0.107388" mass="0.166" diaginertia="0.002997 0.003014 0.000032"/>
            <joint name="RR_calf_joint" class="knee"/>
            <geom name="RR_calf_collision" type="capsule" size="0.012" fromto="0 0 -0.02 0 0 -0.16"/>
            <body name="RR_foot" pos="0 0 -0.2">
              <inertial pos="0 0 0" mass="0.06" diaginertia="9.6e-06 9.6e-06 9.6e-06"/>
              <geom name="RR_foot_collision" class="foot"/>
              <site name="RR_foot_site" size="0.025"/>
            </body>
          </body>
        </body>
      </body>

      <body name="RL_hip" pos="-0.183 0.047 0">
        <inertial pos="0.003311 0.000635 0.000031" mass="0.696" diaginertia="0.000469 0.000807 0.000553"/>
        <joint name="RL_hip_joint" class="abduction"/>
        <geom name="RL_hip_collision" type="cylinder" size="0.046 0.02" pos="0 0.045 0" zaxis="0 1 0"/>
        <body name="RL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013" diaginertia="0.005529 0.005139 0.001367"/>
          <joint name="RL_thigh_joint" class="hip"/>
          <geom name="RL_thigh_collision" type="capsule" size="0.022" fromto="0 0 -0.03 0 0 -0.17"/>
          <body name="RL_calf" pos="0 0 -0.2">
            <inertial pos="0.006435 0 -0.107388" mass="0.166" diaginertia="0.002997 0.003014 0.000032"/>
            <joint name="RL_calf_joint" class="knee"/>
            <geom name="RL_calf_collision" type="capsule" size="0.012" fromto="0 0 -0.02 0 0 -0.16"/>
            <body name="RL_foot" pos="0 0 -0.2">
              <inertial pos="0 0 0" mass="0.06" diaginertia="9.6e-06 9.6e-06 9.6e-06"/>
              <geom name="RL_foot_collision" class="foot"/>
              <site name="RL_foot_site" size="0.025"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- the hips touch the trunk box by construction; their contact would only fight the model -->
    <exclude body1="trunk" body2="FR_hip"/>
    <exclude body1="trunk" body2="FL_hip"/>
    <exclude body1="trunk" body2="RR_hip"/>
    <exclude body1="trunk" body2="RL_hip"/>
  </contact>

  <actuator>
    <motor name="FR_hip" joint="FR_hip_joint" ctrlrange="-33.5 33.5"/>
    <motor name="FR_thigh" joint="FR_thigh_joint" ctrlrange="-33.5 33.5"/>
    <motor name="FR_calf" joint="FR_calf_joint" ctrlrange="-33.5 33.5"/>
    <motor name="FL_hip" joint="FL_hip_joint" ctrlrange="-33.5 33.5"/>
    <motor name="FL_thigh" joint="FL_thigh_joint" ctrlrange="-33.5 33.5"/>
    <motor name="FL_calf" joint="FL_calf_joint" ctrlrange="-33.5 33.5"/>
    <motor name="RR_hip" joint="RR_hip_joint" ctrlrange="-33.5 33.5"/>
    <motor name="RR_thigh" joint="RR_thigh_joint" ctrlrange="-33.5 33.5"/>
    <motor name="RR_calf" joint="RR_calf_joint" ctrlrange="-33.5 33.5"/>
    <motor name="RL_hip" joint="RL_hip_joint" ctrlrange="-33.5 33.5"/>
    <motor name="RL_thigh" joint="RL_thigh_joint" ctrlrange="-33.5 33.5"/>
    <motor name="RL_calf" joint="RL_calf_joint" ctrlrange="-33.5 33.5"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <touch name="FR_foot_force" site="FR_foot_site"/>
    <touch name="FL_foot_force" site="FL_foot_site"/>
    <touch name="RR_foot_force" site="RR_foot_site"/>
    <touch name="RL_foot_force" site="RL_foot_site"/>
  </sensor>
</mujoco>
