<mujoco model="vertical-acrylic-payload">
  <!-- Vertical climbing on acrylic carrying 10 g (paper Sec. IV-C, Fig. 10d). Gravity points
       along -x, the crawl direction reversed: the robot climbs +x. Gravity is rotated instead
       of the substrate so every scene shares one frame (crawl axis x, substrate normal z), one
       home key and one meaning of 'speed along x'. The payload hangs from the frame's rear
       edge (site payload_mount) by an inextensible thread (connect equality); it is visual
       only (contype 0), as a weight hanging clear of the wall. -->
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
          noslip_iterations="3" gravity="-9.81 0 0"/>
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
    <body name="payload" pos="-0.031 0 0.00065">
      <freejoint name="payload_free"/>
      <!-- 10 g (paper Sec. IV-C); the sphere is for display only. -->
      <inertial pos="0 0 0" mass="0.010" diaginertia="1.0e-8 1.0e-8 1.0e-8"/>
      <geom name="payload_geom" type="sphere" size="0.005" contype="0" conaffinity="0"
            mass="0" rgba="0.8 0.6 0.2 1"/>
      <site name="payload_hook" pos="0.006 0 0" size="0.0005"/>
    </body>
  </worldbody>
  <contact>
    <!-- pad/substrate pairs: their sliding friction is design.substrates' for this scene's
         substrate (custom text "substrate"), set by bistable_robot.model_builder. -->
    <pair name="pad_front_contact" class="pad_contact" geom1="pad_front_geom" geom2="substrate"/>
    <pair name="pad_middle_contact" class="pad_contact" geom1="pad_middle_geom" geom2="substrate"/>
    <pair name="pad_rear_contact" class="pad_contact" geom1="pad_rear_geom" geom2="substrate"/>
  </contact>
  <equality>
    <!-- the thread: hook held at the frame's rear edge. -->
    <connect name="payload_thread" site1="payload_hook" site2="payload_mount"/>
  </equality>
  <keyframe>
    <!-- frame at the origin, shuttle centred, pads on their seats (slide q = 0); payload hanging 6 mm behind the frame -->
    <key name="home" qpos="0 0 0 1 0 0 0 0 0 0 0 -0.031 0 0.00065 1 0 0 0"/>
  </keyframe>
</mujoco>
