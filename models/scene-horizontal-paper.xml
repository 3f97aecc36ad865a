<mujoco model="horizontal-paper">
  <!-- Horizontal crawling on paper (paper Sec. IV-B, Fig. 10a). -->
  <include file="robot.xml"/>
  <!-- timestep 0.1 ms: the crawl speeds converge there (docs/accuracy.md, from
       scripts/accuracy_study.py: within 0.1 % of a 12.5 us reference at 0.1 ms, where
       0.25 ms is 3.6 % off at 2 Hz and 5.7 % on the vertical climb; the current-limited
       drive and the membrane's fast branches make the crawl a slow force balance between
       a releasing and an engaging pad, which a coarse step shifts). The benches stay at
       0.25 ms, where their numbers converge. 10 steps per 1 ms pad-contact time constant.
       implicitfast: joint and actuator damping implicit at no extra cost.
       cone elliptic + impratio 10 + noslip_iterations 3: soft contacts otherwise creep
       (docs/sources.md, Soft contacts creep: 819 um/s on defaults, 64 um/s elliptic/impratio 10, ~0.01 um/s with
       noslip); a held pad must hold on a crawler whose stride is 3.4 mm. Measured here:
       a held pad at half its capacity creeps 0.0005-0.01 um/s. -->
  <option timestep="0.0001" integrator="implicitfast" cone="elliptic" impratio="10"
          noslip_iterations="3"/>
  <visual>
    <global azimuth="-90" elevation="-25"/>
    <map znear="0.001" zfar="5"/>
    <headlight diffuse="0.45 0.45 0.45" ambient="0.25 0.25 0.25" specular="0 0 0"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.93 0.92 0.88" rgb2="0.88 0.87 0.83"
             width="300" height="300" mark="edge" markrgb="0.5 0.5 0.5"/>
    <material name="substrate" texture="grid" texrepeat="20 20" reflectance="0.05"/>
  </asset>
  <custom>
    <!-- The substrate of this scene: the model builder gives the pads its friction. -->
    <text name="substrate" data="paper"/>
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
  <keyframe>
    <!-- frame at the origin, shuttle centred, pads on their seats (slide q = 0) -->
    <key name="home" qpos="0 0 0 1 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
