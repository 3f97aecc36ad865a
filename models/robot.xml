<!--
  Bi-stable thin soft crawler with the Bi-DEA shuttle actuator of user dynamics and user bias,
  driven by the one Python callback of bistable_robot.simulator (mjcb_act_bias), which also sets
  the rates of the pads' adhesion lag. Compiles without callbacks installed; cannot be stepped
  meaningfully without them (use robot_builtin.xml for that). Bodies and pads: robot_core.xml.
-->
<mujoco model="bistable_crawler">
  <compiler angle="radian" autolimits="true"/>
  <include file="robot_core.xml"/>
  <actuator>
    <!-- Bi-DEA on the shuttle. ctrl: Sector II voltage / 4 kV (Sector I's is the ctrl of
         "sector_i" below). act[0:4]: the four internal (dashpot) stretches of the
         elastomer's network B, (xi_x, xi_y) of Sector I then of Sector II, so they are part
         of the state (reset, saved, restored with it). One Python callback, the USER BIAS
         of this actuator, computes per step the whole force F_D - F_M (returned as the
         bias) and, in the same pass, the rates of every state the robot's law owns: the
         four stretches and the three pads' levels, written into d.act_dot. MuJoCo calls
         the bias after it has computed every actuator's act_dot (mj_fwdActuation), so
         these writes are the ones it integrates; no dyn callback is installed (with
         dyntype user and actdim > 1 MuJoCo then leaves act_dot at 0 for the callback to
         fill). Everything the callback reads or writes is in MjData: a step is a function
         of (model, data) alone, so threads (mujoco.rollout) and copies of the data step
         alike. Gain fixed at 0: no ctrl-proportional force. The force is explicit under
         implicitfast (FIELD_NOTES 3.4). -->
    <general name="shuttle" joint="shuttle_slide" gaintype="fixed" gainprm="0" biastype="user"
             dyntype="user" actdim="4" ctrlrange="0 1"/>
    <!-- Sector I voltage / 4 kV. No force of its own (gain 0, no bias): it only carries the
         second sector's control into MjData, where the shuttle's callback reads it, so
         both sectors can be driven at once (a controller's choice; the paper's gait never
         does). -->
    <general name="sector_i" joint="shuttle_slide" gaintype="fixed" gainprm="0" ctrlrange="0 1"/>
    <!-- Pads. ctrl: the steady adhesion level (V / 2.5 kV)^2 the pad is driven towards;
         act: the adhesion level it has reached, which sets the force (gain x act). The lag
         has two time constants, engage while the level rises and release while it falls
         (pad.py: 63 ms / 0.32 s, literature geometric means), which no built-in filter
         has: the shuttle's callback replaces MuJoCo's act_dot (the integrator's, ctrl) by
         the exact first-order rate (target - act) (1 - exp(-dt / tau)) / dt, which the
         integrator's Euler step turns into the exact update for any timestep
         (FIELD_NOTES 3.5). The choice of tau is made per step from (ctrl, act) in MjData;
         nothing is written into the model. -->
    <general name="pad_front_adhesion" class="pad_adhesion" body="pad_front" dyntype="integrator"
             actlimited="true" actrange="0 4"/>
    <general name="pad_middle_adhesion" class="pad_adhesion" body="pad_middle" dyntype="integrator"
             actlimited="true" actrange="0 4"/>
    <general name="pad_rear_adhesion" class="pad_adhesion" body="pad_rear" dyntype="integrator"
             actlimited="true" actrange="0 4"/>
  </actuator>
</mujoco>
