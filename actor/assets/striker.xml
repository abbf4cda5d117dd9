<!--
  trgail: Striker task model (7-DoF PR2-like right arm striking a ball into a
  fenced goal).

  This is the project's own MJCF, written by hand from the numbers in
  shared/TASKS.md (sections 1, 2 and 3 "Striker"); it is not a copy of any other
  project's file. Target: MuJoCo 2.2.2 (Debian) and later.

  Layout contract used by the environment code (do not reorder):
    qpos/dof 0..6  arm joints  r_shoulder_pan .. r_wrist_roll
    qpos/dof 7..8  obj_slidey, obj_slidex (the ball)
    ctrl 0..6      one motor per arm joint, same order, ctrlrange +-3
    mocap 0        body "goal": placed by writing d->mocap_pos / d->mocap_quat
  Observation bodies: tips_arm (hand), object, goal (frame origins, xpos).

  Deliberate differences from the original task (TASKS.md 3 "Quirk", 10):
    * the goal is a fixed mocap body instead of a free body, so it never drifts
      or tumbles (nq = nv = 9 instead of 16/15); its invisible inertia box is
      therefore dropped, and its geom masses have no effect;
    * the fence planks are lifted 4 mm (bottoms 6 mm above the table instead of
      2 mm), so no plank sits inside the pair contact margin against the table
      (0.004 = sum of geom margins in recent MuJoCo; MuJoCo 2.2.2 uses the
      larger of the two, 0.002).

  Units: metres, radians, kg, seconds. Inertia comes from geoms (density).
  Geom defaults switch collisions off (contype=conaffinity=0); only the table,
  the hand, the ball and the fence collide. condim 1 => frictionless contacts.
-->
<mujoco model="trgail_striker">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" integrator="Euler" iterations="20" gravity="0 0 0"/>

  <default>
    <joint armature="0.04" damping="1" limited="true"/>
    <geom density="300" margin="0.002" condim="1" contype="0" conaffinity="0"
          friction="0 0 0" rgba="0.7 0.7 0 1"/>
    <motor gear="1" ctrllimited="true" ctrlrange="-3 3"/>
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
                      <!-- crossbar behind the striking plate -->
                      <geom name="hand_crossbar" class="hand" type="capsule"
                            fromto="0 -0.1 0 0 0.1 0" size="0.02"/>

                      <!-- observation "hand" body; its origin is the wrist centre.
                           Striking plate: 6 mm thick, 0.24 wide, 0.10 tall, face normal
                           to local x, centre 0.017 in front of the wrist. -->
                      <body name="tips_arm" pos="0 0 0">
                        <geom name="striking_plate" class="hand" type="box"
                              pos="0.017 0 0" size="0.003 0.12 0.05"/>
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

    <!-- ============ object: ball in the plane z = -0.27 (qpos 7..8) ============
         Bottom 5 mm above the table (beyond the 4 mm margin). Mass 0.1571. -->
    <body name="object" pos="0 0 -0.27">
      <joint name="obj_slidey" type="slide" axis="0 1 0" range="-10.3 10.3"
             damping="0.5" armature="0.1"/>
      <joint name="obj_slidex" type="slide" axis="1 0 0" range="-10.3 10.3"
             damping="0.5" armature="0.1"/>
      <geom name="object" type="sphere" size="0.05"
            contype="1" conaffinity="0" rgba="1 1 1 1"/>
    </body>

    <!-- ============ goal: fixed (mocap) coaster with a fence ============
         Origin 2 mm above the table. The fence (three planks at radius 0.075 on
         local +y, rotated about z by 0, +0.785, -0.785) forms a ~136 deg arc that
         is open toward local -y. Plank i: pos = (-0.075 sin a, 0.075 cos a, 0.044),
         euler = (0, 0, a); bottoms at local z 0.004 (world -0.319). The planks
         collide with the ball, the hand and the table (contype 0, conaffinity 1);
         the coaster never collides. -->
    <body name="goal" mocap="true" pos="0 0 -0.323">
      <geom name="coaster" type="cylinder" size="0.08 0.001" rgba="1 0 0 1"/>
      <geom name="fence_centre" type="box" size="0.032 0.001 0.04"
            pos="0 0.075 0.044" euler="0 0 0"
            contype="0" conaffinity="1" rgba="0.4 0.25 0.1 1"/>
      <geom name="fence_left" type="box" size="0.032 0.001 0.04"
            pos="-0.053012 0.053054 0.044" euler="0 0 0.785"
            contype="0" conaffinity="1" rgba="0.4 0.25 0.1 1"/>
      <geom name="fence_right" type="box" size="0.032 0.001 0.04"
            pos="0.053012 0.053054 0.044" euler="0 0 -0.785"
            contype="0" conaffinity="1" rgba="0.4 0.25 0.1 1"/>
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
