<!--
  trgail: Thrower task model (7-DoF PR2-like right arm with a basket, throwing a
  ball into a box on the table).

  This is the project's own MJCF, written by hand from the numbers in
  shared/TASKS.md (sections 1, 2, 2b and 3 "Thrower"); it is not a copy of any
  other project's file. Target: MuJoCo 2.2.2 (Debian) and later.

  Layout contract used by the environment code (do not reorder):
    qpos/dof 0..6    arm joints  r_shoulder_pan .. r_wrist_roll
    qpos/dof 7..8    goal_slidey, goal_slidex (the box)
    qpos 9..15       ball_free (x y z qw qx qy qz), dof 9..14
    ctrl 0..6        one motor per arm joint, same order,
                     ctrlrange +-10 (pan, lift, upper-arm roll, elbow), +-15 (rest)
  Observation bodies: r_wrist_roll_link (hand), ball, goal (frame origins, xpos).

  Gravity is on. The arm is nearly massless (geom density 0.0001, pan column
  density 1); its dynamics come from joint armature 0.75 and damping 1.
  Measured under MuJoCo 2.2.2 (pair margin = max of the geom margins = 0.002):
  ball at rest on the box floor z ~ -0.2904, on the table z ~ -0.2934; test
  "in the box" with a ball/goal_floor contact, not with a height alone.
  Units: metres, radians, kg, seconds. Inertia comes from geoms (density).
  Geom defaults switch collisions off (contype=conaffinity=0); only the table,
  the basket, the ball and the box collide. condim 1 => frictionless contacts.
-->
<mujoco model="trgail_thrower">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" integrator="Euler" iterations="20" gravity="0 0 -9.81"/>

  <default>
    <joint armature="0.75" damping="1" limited="true"/>
    <geom density="300" margin="0.002" condim="1" contype="0" conaffinity="0"
          friction="0.8 0.1 0.1" rgba="0.7 0.7 0 1"/>
    <motor gear="1" ctrllimited="true"/>
    <!-- nearly massless arm links -->
    <default class="arm">
      <geom density="0.0001"/>
      <!-- colliding basket geoms -->
      <default class="hand">
        <geom contype="1" conaffinity="1" rgba="0.2 0.6 0.9 1"/>
      </default>
    </default>
    <!-- box walls and corner posts: collide with the ball and the table -->
    <default class="box_wall">
      <geom contype="1" conaffinity="0" rgba="0.4 0.25 0.1 1"/>
    </default>
  </default>

  <worldbody>
    <light diffuse="0.5 0.5 0.5" pos="0 0 3" dir="0 0 -1"/>
    <!-- table surface at z = -0.325 (a plane has no thickness) -->
    <geom name="table" type="plane" pos="0 0.5 -0.325" size="1 1 0.1"
          contype="1" conaffinity="1" rgba="0.9 0.9 0.9 1"/>

    <!-- ===================== arm (qpos 0..6) =====================
         Bodies 1-6 as in Pusher/Striker; the forearm is tilted 0.392 rad about
         x so at q=0 it points up (world direction (0,-0.382,0.924)). -->
    <body name="r_shoulder_pan_link" pos="0 -0.6 0" childclass="arm">
      <joint name="r_shoulder_pan_joint" type="hinge" axis="0 0 1" range="-0.4854 1.214602"/>
      <geom name="pan_column" type="capsule" fromto="0 0 -0.4 0 0 0.2" size="0.1" density="1"/>
      <!-- decorative "head" spheres (no collision) -->
      <geom type="sphere" pos="-0.06 0.05 0.2" size="0.05" rgba="0.3 0.3 0.3 1"/>
      <geom type="sphere" pos="0.06 0.05 0.2" size="0.05" rgba="0.3 0.3 0.3 1"/>
      <geom type="sphere" pos="-0.06 0.09 0.2" size="0.03" rgba="1 1 1 1"/>
      <geom type="sphere" pos="0.06 0.09 0.2" size="0.03" rgba="1 1 1 1"/>

      <body name="r_shoulder_lift_link" pos="0.1 0 0">
        <joint name="r_shoulder_lift_joint" type="hinge" axis="0 1 0" range="-0.5236 0.7963"/>
        <geom type="capsule" fromto="0 -0.1 0 0 0.1 0" size="0.1"/>

        <body name="r_upper_arm_roll_link" pos="0 0 0">
          <joint name="r_upper_arm_roll_joint" type="hinge" axis="1 0 0" range="-1.5 1.7"/>
          <geom type="capsule" fromto="-0.1 0 0 0.1 0 0" size="0.02"/>

          <body name="r_upper_arm_link" pos="0 0 0">
            <geom name="upper_arm" type="capsule" fromto="0 0 0 0.4 0 0" size="0.06"/>

            <body name="r_elbow_flex_link" pos="0.4 0 0">
              <joint name="r_elbow_flex_joint" type="hinge" axis="0 1 0" range="-0.7 0.7"/>
              <geom type="capsule" fromto="0 -0.02 0 0 0.02 0" size="0.06"/>

              <body name="r_forearm_roll_link" pos="0 0 0">
                <joint name="r_forearm_roll_joint" type="hinge" axis="1 0 0" range="-1.5 1.5"/>
                <geom type="capsule" fromto="-0.1 0 0 0.1 0 0" size="0.02"/>

                <!-- forearm along local z -->
                <body name="r_forearm_link" pos="0 0 0" euler="0.392 0 0">
                  <geom name="forearm" type="capsule" fromto="0 0 0 0 0 0.291" size="0.05"/>

                  <!-- wrist flex hinge = forearm long axis (local z) -->
                  <body name="r_wrist_flex_link" pos="0 0 0.321" euler="0 0 1.57">
                    <joint name="r_wrist_flex_joint" type="hinge" axis="0 0 1" range="-1.0 1.0"/>
                    <geom type="capsule" fromto="0 -0.02 0 0 0.02 0" size="0.01"/>

                    <!-- wrist roll: hinge local y (world ~ -x at q=0); local x ~ +z,
                         local z ~ -y. Observation "hand" = this body's origin,
                         (0.5,-0.7226,0.2967) at q=0. -->
                    <body name="r_wrist_roll_link" pos="0 0 0" euler="0 -1.178 0">
                      <joint name="r_wrist_roll_joint" type="hinge" axis="0 1 0" range="0 2.25"/>
                      <geom name="basket_bar" class="hand" type="capsule"
                            fromto="0 -0.05 0 0 0.05 0" size="0.01"/>
                      <!-- basket: 7 fingers (r 0.005) forming a half-cylinder of
                           radius 0.075 along local z, 0.225 long, closing to a point
                           on the axis; at q=0 it hangs below the wrist axis and opens
                           upward, holding the ball. -->
                      <body name="r_basket_finger1" pos="0 0 0" childclass="hand" euler="0 0 0.392">
                        <geom type="capsule" fromto="0 0.025 0 0 0.075 0.075" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.075 0 0.075 0.15" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.15 0 0 0.225" size="0.005"/>
                      </body>
                      <body name="r_basket_finger2" pos="0 0 0" childclass="hand" euler="0 0 0.785">
                        <geom type="capsule" fromto="0 0.025 0 0 0.075 0.075" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.075 0 0.075 0.15" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.15 0 0 0.225" size="0.005"/>
                      </body>
                      <body name="r_basket_finger3" pos="0 0 0" childclass="hand" euler="0 0 1.178">
                        <geom type="capsule" fromto="0 0.025 0 0 0.075 0.075" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.075 0 0.075 0.15" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.15 0 0 0.225" size="0.005"/>
                      </body>
                      <body name="r_basket_finger4" pos="0 0 0" childclass="hand" euler="0 0 1.57">
                        <geom type="capsule" fromto="0 0.025 0 0 0.075 0.075" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.075 0 0.075 0.15" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.15 0 0 0.225" size="0.005"/>
                      </body>
                      <body name="r_basket_finger5" pos="0 0 0" childclass="hand" euler="0 0 1.96">
                        <geom type="capsule" fromto="0 0.025 0 0 0.075 0.075" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.075 0 0.075 0.15" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.15 0 0 0.225" size="0.005"/>
                      </body>
                      <body name="r_basket_finger6" pos="0 0 0" childclass="hand" euler="0 0 2.355">
                        <geom type="capsule" fromto="0 0.025 0 0 0.075 0.075" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.075 0 0.075 0.15" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.15 0 0 0.225" size="0.005"/>
                      </body>
                      <body name="r_basket_finger7" pos="0 0 0" childclass="hand" euler="0 0 2.74">
                        <geom type="capsule" fromto="0 0.025 0 0 0.075 0.075" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.075 0 0.075 0.15" size="0.005"/>
                        <geom type="capsule" fromto="0 0.075 0.15 0 0 0.225" size="0.005"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <!-- ============ goal: open box on the table (qpos 7..8) ============
         Slides in x/y only (armature 0.75, damping 1). Total mass 0.0722.
         Floor 0.15 x 0.15, top at world z -0.322; walls 6 cm tall. The -x wall
         sits at -0.076 (the source is slightly asymmetric; kept). -->
    <body name="goal" pos="0.575 0.5 -0.328">
      <joint name="goal_slidey" type="slide" axis="0 1 0" range="-10.3 10.3" damping="1.0" armature="0.75"/>
      <joint name="goal_slidex" type="slide" axis="1 0 0" range="-10.3 10.3" damping="1.0" armature="0.75"/>
      <geom name="goal_floor" type="box" pos="0 0 0.005" size="0.075 0.075 0.001"
            density="1000" contype="1" conaffinity="1" rgba="1 0 0 1"/>
      <geom name="goal_wall_py" class="box_wall" type="box" pos="0 0.075 0.034" size="0.075 0.001 0.03"/>
      <geom name="goal_wall_my" class="box_wall" type="box" pos="0 -0.075 0.034" size="0.075 0.001 0.03"/>
      <geom name="goal_wall_px" class="box_wall" type="box" pos="0.075 0 0.034" size="0.001 0.075 0.03"/>
      <geom name="goal_wall_mx" class="box_wall" type="box" pos="-0.076 0 0.034" size="0.001 0.075 0.03"/>
      <geom name="goal_post_pp" class="box_wall" type="capsule" fromto="0.073 0.073 0.0075 0.073 0.073 0.06" size="0.005"/>
      <geom name="goal_post_pm" class="box_wall" type="capsule" fromto="0.073 -0.073 0.0075 0.073 -0.073 0.06" size="0.005"/>
      <geom name="goal_post_mp" class="box_wall" type="capsule" fromto="-0.073 0.073 0.0075 -0.073 0.073 0.06" size="0.005"/>
      <geom name="goal_post_mm" class="box_wall" type="capsule" fromto="-0.073 -0.073 0.0075 -0.073 -0.073 0.06" size="0.005"/>
    </body>

    <!-- ============ ball (qpos 9..15, free) ============
         Starts just above the basket and settles into it under gravity.
         Mass 0.002827. -->
    <body name="ball" pos="0.5 -0.8 0.275">
      <joint name="ball_free" type="free" limited="false" armature="0" damping="0"/>
      <geom name="ball" type="sphere" size="0.03" density="25"
            contype="1" conaffinity="1" rgba="1 1 1 1"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="r_shoulder_pan_joint" joint="r_shoulder_pan_joint" ctrlrange="-10 10"/>
    <motor name="r_shoulder_lift_joint" joint="r_shoulder_lift_joint" ctrlrange="-10 10"/>
    <motor name="r_upper_arm_roll_joint" joint="r_upper_arm_roll_joint" ctrlrange="-10 10"/>
    <motor name="r_elbow_flex_joint" joint="r_elbow_flex_joint" ctrlrange="-10 10"/>
    <motor name="r_forearm_roll_joint" joint="r_forearm_roll_joint" ctrlrange="-15 15"/>
    <motor name="r_wrist_flex_joint" joint="r_wrist_flex_joint" ctrlrange="-15 15"/>
    <motor name="r_wrist_roll_joint" joint="r_wrist_roll_joint" ctrlrange="-15 15"/>
  </actuator>
</mujoco>
