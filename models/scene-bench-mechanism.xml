<mujoco model="bench-mechanism">
  <!-- Mechanism bench (paper Fig. 4b): frame welded to the world, shuttle dragged by a stiff
       position servo 'drag' whose target the caller ramps at 0.1 mm/s; the servo force (sensor
       drag_force) is the load cell reading. Pads stay off. -->
  <include file="robot.xml"/>
  <!-- timestep 0.25 ms: docs/sources.md, Timestep (crawl prototype against a 0.05 ms run: 0.5 ms
       +3 %, 0.2 ms +0.7 %, 2 ms blew up); 4 steps per 1 ms pad-contact time constant.
       Measured here with the builtin servo: advance per cycle within 0.02 % from 0.5 ms to
       0.05 ms; the user (Bi-DEA) dynamics are what the margin is kept for.
       implicitfast: joint and actuator damping implicit at no extra cost.
       cone elliptic + impratio 10 + noslip_iterations 3: soft contacts otherwise creep
       (docs/sources.md, Soft contacts creep: 819 um/s on defaults, 64 um/s elliptic/impratio 10, ~0.01 um/s with
       noslip); a held pad must hold on a crawler whose stride is 3.4 mm. Measured here:
       a held pad at half its capacity creeps 0.0005-0.01 um/s. -->
  <option timestep="0.00025" integrator="implicitfast" cone="elliptic" impratio="10"
          noslip_iterations="3"/>
  <visual>
    <global azimuth="-90" elevation="-25"/>
    <map znear="0.001" zfar="5"/>
    <headlight diffuse="0.45 0.45 0.45" ambient="0.25 0.25 0.25" specular="0 0 0"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.75 0.85 0.9" rgb2="0.7 0.8 0.85"
             width="300" height="300" mark="edge" markrgb="0.5 0.5 0.5"/>
    <material name="substrate" texture="grid" texrepeat="20 20" reflectance="0.05"/>
  </asset>
  <custom>
    <!-- The substrate of this scene: the model builder gives the pads its friction. -->
    <text name="substrate" data="acrylic"/>
  </custom>
  <worldbody>
    <light name="top" pos="0 0 1" dir="0 0 -1" directional="true"/>
    <!-- The substrate: plane z = 0. conaffinity 2: touched by frame/shuttle geoms only;
         the pads meet it through the explicit pairs below. Its sliding friction (a
         placeholder here) is design.substrates' for this scene, set by the model builder. -->
    <geom name="substrate" type="plane" size="0.5 0.5 0.01" material="substrate"
          contype="0" conaffinity="2" friction="1 0.005 0.0001"/>
  </worldbody>
  <contact>
    <!-- pad/substrate pairs: their sliding friction is design.substrates' for this scene's
         substrate (custom text "substrate"), set by bistable_robot.model_builder. -->
    <pair name="pad_front_contact" class="pad_contact" geom1="pad_front_geom" geom2="substrate"/>
    <pair name="pad_middle_contact" class="pad_contact" geom1="pad_middle_geom" geom2="substrate"/>
    <pair name="pad_rear_contact" class="pad_contact" geom1="pad_rear_geom" geom2="substrate"/>
  </contact>
  <equality>
    <!-- frame fixed at its home pose (weld to the world); solref 1 ms: a stiff weld, the
         default 20 ms one lets 0.4 N shuttle forces move a 1.7 g frame visibly. -->
    <weld name="frame_fixed" body1="frame" solref="0.001 1"/>
  </equality>
  <actuator>
    <!-- drag: kp 2000 N/m, so the 0.4 N peak mechanism force lags 0.2 mm behind the
         target; kv 1 N s/m, overdamped for the 0.1 g shuttle (implicit under implicitfast);
         forcerange +-1 N, 2.5 x the Bi-DEA's 0.4 N. ctrl: target shuttle position, m, in
         the joint's coordinate (q = 0 at the bonded state a5, q = +a5 at the as-cut state a1
         for the bond at a5); ramp it at 1e-4 m/s (0.1 mm/s). Range +-10 mm, the joint's. -->
    <position name="drag" joint="shuttle_slide" kp="2000" kv="1" ctrlrange="-0.01 0.01"
              forcerange="-1 1"/>
  </actuator>
  <sensor>
    <actuatorfrc name="drag_force" actuator="drag"/>
  </sensor>
  <keyframe>
    <!-- frame at the origin, shuttle centred, pads on their seats (slide q = 0); the weld holds the frame here -->
    <key name="home" qpos="0 0 0 1 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
