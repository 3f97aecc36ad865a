<!--
  Same robot as robot.xml, the Bi-DEA replaced by a built-in position servo on the shuttle
  (no callbacks): for tests, gait prototyping and the speed benchmark. A scene is switched
  to this variant by loading it with "robot.xml" swapped for "robot_builtin.xml" in its
  include (see README.md).
-->
<mujoco model="bistable_crawler_builtin">
  <compiler angle="radian" autolimits="true"/>
  <include file="robot_core.xml"/>
  <actuator>
    <!-- ctrl: shuttle target position, m, within the Bi-DEA (h = 4 mm) stroke of 4.35 mm.
         kp 400 N/m: 0.4 N (Bi-DEA maximum force, paper Sec. IV-C) at 1 mm error;
         forcerange caps it at that 0.4 N. kv 2 N s/m: about critical for the 1.8 g robot
         pushed by an anchored shuttle (2 sqrt(kp m) = 1.7), implicit under implicitfast.
         timeconst 50 ms (one activation, filtered target): a step of the target is
         followed in ~0.15 s, not in 5 ms. Measured with an unfiltered target and kv 0.5: the
         frame hit 1.1 m/s, the anchored middle pad's normal force rang down to 0.78 N and
         it slipped 0.9 mm per stroke (20 % too fast a crawl on paper). The real Bi-DEA is
         viscoelastic and slow; this stand-in only has to be tame. -->
    <position name="shuttle" joint="shuttle_slide" kp="400" kv="2" timeconst="0.05"
              ctrlrange="-0.002175 0.002175" forcerange="-0.4 0.4"/>
    <!-- Pads with no lag: ctrl is the adhesion level itself, (V / 2.5 kV)^2. -->
    <general name="pad_front_adhesion" class="pad_adhesion" body="pad_front"/>
    <general name="pad_middle_adhesion" class="pad_adhesion" body="pad_middle"/>
    <general name="pad_rear_adhesion" class="pad_adhesion" body="pad_rear"/>
  </actuator>
</mujoco>
