<!--
  trgail: Pusher task model (7-DoF PR2-like right arm pushing a puck to a goal disc).

  This is the project's own MJCF, written by hand from the numbers in
  shared/TASKS.md (sections 1, 2 and 3 "Pusher"); it is not a copy of any other
  project's file. Target: MuJoCo 2.2.2 (Debian) and later.

  Layout contract used by the environment code (do not reorder):
    qpos/dof 0..6  arm joints  r_shoulder_pan .. r_wrist_roll
    qpos/dof 7..8  obj_slidey, obj_slidex
    qpos/dof 9..10 goal_slidey, goal_slidex
    ctrl 0..6      one motor per arm joint, same order, ctrlrange +-2
  Observation bodies: tips_arm (hand), object, goal (frame origins, xpos).

  Units: metres, radians, kg, seconds. Inertia comes from geoms (density).
  Geom defaults switch collisions off (contype=conaffinity=0); only the table,
  the hand fork and the object collide. condim 1 => frictionless contacts.
-->
<mujoco model="trgail_pusher">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" integrator="Euler" iterations="20" gravity="0 0 0"/>

  <default>
    <joint armature="0.04" damping="1" limited="true"/>
    <geom density="300" margin="0.002" condim="1" contype="0" conaffinity="0"
          friction="0.8 0.1 0.1" rgba="0.7 0.7 0 1"/>
    <motor gear="1" ctrllimited="true" ctrlrange="-2 2"/>
    <!-- colliding hand geoms -->
    <default class="hand">
      <geom contype="1" conaffinity="1" rgba="0.2 0.6 0.9 1"/>
    </default>
  </default>

  <worldbody>
    <light diffuse="0.5 0.5 0.5" pos="0 0 3" dir="0 0 -1"/>
    <!-- table surface at z = -0.325 (a plane has no thickness) -->
    <geom name="table" type="plane" pos="0 0.5 -0.325" size="1 1 0.1"
          contype="1" conaffinity="1" rgba="0.9 0.9 0.9 1"/>

    <!-- ===================== arm (qpos 0..6) ===================== -->
    <body name="r_shoulder_pan_link" pos="0 -0.6 0">
      <joint name="r_shoulder_pan_joint" type="hinge" axis="0 0 1"
             range="-2.2854 1.714602" damping="1.0"/>
      <geom name="pan_column" type="capsule" fromto="0 0 -0.4 0 0 0.2" size="0.1"/>
      <!-- decorative "head" spheres (mass counts, no collision) -->
      <geom type="sphere" pos="-0.06 0.05 0.2" size="0.05" rgba="0.3 0.3 0.3 1"/>
      <geom type="sphere" pos="0.06 0.05 0.2" size="0.05" rgba="0.3 0.3 0.3 1"/>
      <geom type="sphere" pos="-0.06 0.09 0.2" size="0.03" rgba="1 1 1 1"/>
      <geom type="sphere" pos="0.06 0.09 0.2" size="0.03" rgba="1 1 1 1"/>

      <body name="r_shoulder_lift_link" pos="0.1 0 0">
        <joint name="r_shoulder_lift_joint" type="hinge" axis="0 1 0"
               range="-0.5236 1.3963" damping="1.0"/>
        <geom type="capsule" fromto="0 -0.1 0 0 0.1 0" size="0.1"/>

        <body name="r_upper_arm_roll_link" pos="0 0 0">
          <joint name="r_upper_arm_roll_joint" type="hinge" axis="1 0 0"
                 range="-1.5 1.7" damping="0.1"/>
          <geom type="capsule" fromto="-0.1 0 0 0.1 0 0" size="0.02"/>

          <body name="r_upper_arm_link" pos="0 0 0">
            <geom name="upper_arm" type="capsule" fromto="0 0 0 0.4 0 0" size="0.06"/>

            <body name="r_elbow_flex_link" pos="0.4 0 0">
              <joint name="r_elbow_flex_joint" type="hinge" axis="0 1 0"
                     range="-2.3213 0" damping="0.1"/>
              <geom type="capsule" fromto="0 -0.02 0 0 0.02 0" size="0.06"/>

              <body name="r_forearm_roll_link" pos="0 0 0">
                <joint name="r_forearm_roll_joint" type="hinge" axis="1 0 0"
                       range="-1.5 1.5" damping="0.1"/>
                <geom type="capsule" fromto="-0.1 0 0 0.1 0 0" size="0.02"/>

                <body name="r_forearm_link" pos="0 0 0">
                  <geom name="forearm" type="capsule" fromto="0 0 0 0.291 0 0" size="0.05"/>

                  <body name="r_wrist_flex_link" pos="0.321 0 0">
                    <joint name="r_wrist_flex_joint" type="hinge" axis="0 1 0"
                           range="-1.094 0" damping="0.1"/>
                    <geom type="capsule" fromto="0 -0.02 0 0 0.02 0" size="0.01"/>

                    <body name="r_wrist_roll_link" pos="0 0 0">
                      <joint name="r_wrist_roll_joint" type="hinge" axis="1 0 0"
                             range="-1.5 1.5" damping="0.1"/>
                      <!-- U-shaped fork opening toward local +x -->
                      <geom name="fork_crossbar" class="hand" type="capsule"
                            fromto="0 -0.1 0 0 0.1 0" size="0.02"/>
                      <geom name="fork_prong_left" class="hand" type="capsule"
                            fromto="0 0.1 0 0.1 0.1 0" size="0.02"/>
                      <geom name="fork_prong_right" class="hand" type="capsule"
                            fromto="0 -0.1 0 0.1 -0.1 0" size="0.02"/>

                      <!-- observation "hand" body; its origin is the wrist centre -->
                      <body name="tips_arm" pos="0 0 0">
                        <geom name="tip_left" type="sphere" pos="0.1 0.1 0" size="0.01"
                              rgba="0 0.8 0.6 1"/>
                        <geom name="tip_right" type="sphere" pos="0.1 -0.1 0" size="0.01"
                              rgba="0 0.8 0.6 1"/>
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

    <!-- ============ object: puck sliding on the table (qpos 7..8) ============
         Bottom touches the table; no z or rotation DOF. Near-massless
         (Gymnasium v5 variant: density 0.01, no extra sphere); its motion is set
         by the slide armature (0.04) and damping (0.5). -->
    <body name="object" pos="0.45 -0.05 -0.275">
      <joint name="obj_slidey" type="slide" axis="0 1 0" range="-10.3213 10.3" damping="0.5"/>
      <joint name="obj_slidex" type="slide" axis="1 0 0" range="-10.3213 10.3" damping="0.5"/>
      <geom name="object" type="cylinder" size="0.05 0.05" density="0.01"
            contype="1" conaffinity="0" rgba="1 1 1 1"/>
    </body>

    <!-- ============ goal: flat visual disc (qpos 9..10, kept at 0) ============ -->
    <body name="goal" pos="0.45 -0.05 -0.323">
      <joint name="goal_slidey" type="slide" axis="0 1 0" range="-10.3213 10.3" damping="0.5"/>
      <joint name="goal_slidex" type="slide" axis="1 0 0" range="-10.3213 10.3" damping="0.5"/>
      <geom name="goal" type="cylinder" size="0.08 0.001" density="0.00001"
            contype="0" conaffinity="0" rgba="1 0 0 1"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="r_shoulder_pan_joint" joint="r_shoulder_pan_joint"/>
    <motor name="r_shoulder_lift_joint" joint="r_shoulder_lift_joint"/>
    <motor name="r_upper_arm_roll_joint" joint="r_upper_arm_roll_joint"/>
    <motor name="r_elbow_flex_joint" joint="r_elbow_flex_joint"/>
    <motor name="r_forearm_roll_joint" joint="r_forearm_roll_joint"/>
    <motor name="r_wrist_flex_joint" joint="r_wrist_flex_joint"/>
    <motor name="r_wrist_roll_joint" joint="r_wrist_roll_joint"/>
  </actuator>
</mujoco>
