<!--
  Bi-stable thin soft crawler with the Bi-DEA shuttle actuator of user dynamics, driven by the
  Python callback of bistable_robot.simulator (mjcb_act_dyn), and the pads' adhesion lag as
  built-in filters. Compiles without callbacks installed; cannot be stepped meaningfully without
  them (use robot_builtin.xml for that). Bodies and pads: robot_core.xml.
-->
<mujoco model="bistable_crawler">
  <compiler angle="radian" autolimits="true"/>
  <include file="robot_core.xml"/>
  <actuator>
    <!-- Bi-DEA on the shuttle. ctrl: Sector II voltage / 4 kV (Sector I's is the ctrl of
         "sector_i" below). act[0:4]: the four internal (dashpot) stretches of the
         elastomer's network B, (xi_x, xi_y) of Sector I then of Sector II, so they are part
         of the state (reset, saved, restored with it). The dyn callback computes the rates
         (it writes d.act_dot itself: with dyntype user and actdim > 1 its return value is
         ignored, FIELD_NOTES 3.3) and, in the same pass, the whole force F_D - F_M, which it
         writes as biasprm[0] of this affine bias (biasprm 1, 2 stay 0): MuJoCo computes all
         act_dot before any actuator force, so the force applies in the same step, and one
         Python call per step is saved against a user bias (measured bit-identical). The
         gain is fixed at 0 because MuJoCo multiplies a gain by the LAST activation element
         only. The force is explicit under implicitfast (FIELD_NOTES 3.4). -->
    <general name="shuttle" joint="shuttle_slide" gaintype="fixed" gainprm="0" biastype="affine"
             biasprm="0 0 0" dyntype="user" actdim="4" ctrlrange="0 1"/>
    <!-- Sector I voltage / 4 kV. No force of its own (gain 0, no bias): it only carries the
         second sector's control into MjData, where the shuttle's dyn callback reads it, so
         both sectors can be driven at once (a controller's choice; the paper's gait never
         does). -->
    <general name="sector_i" joint="shuttle_slide" gaintype="fixed" gainprm="0" ctrlrange="0 1"/>
    <!-- Pads. ctrl: the steady adhesion level (V / 2.5 kV)^2 the pad is driven towards;
         act: the adhesion level it has reached, which sets the force (gain x act). The lag
         is MuJoCo's exact first-order filter (filterexact, exact for any timestep,
         FIELD_NOTES 3.5), so it is part of MuJoCo's state; its time constant (dynprm) is set
         by bistable_robot.simulator whenever the target changes: the engage time constant
         while rising, the release one while falling (pad.py: 63 ms / 0.32 s, literature
         geometric means). -->
    <general name="pad_front_adhesion" class="pad_adhesion" body="pad_front" dyntype="filterexact"
             dynprm="0.063" actlimited="true" actrange="0 4"/>
    <general name="pad_middle_adhesion" class="pad_adhesion" body="pad_middle" dyntype="filterexact"
             dynprm="0.063" actlimited="true" actrange="0 4"/>
    <general name="pad_rear_adhesion" class="pad_adhesion" body="pad_rear" dyntype="filterexact"
             dynprm="0.063" actlimited="true" actrange="0 4"/>
  </actuator>
</mujoco>
