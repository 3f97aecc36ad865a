"""The MuJoCo glue: one crawling robot in one scene, its actuator callback, and a gait run.

This is the only module that owns an ``MjModel``/``MjData``. The shuttle actuator of
``models/robot.xml`` is driven by one Python callback, the user bias of the shuttle,
dispatched per model through :mod:`bistable_robot.sim.mjcb` so that simulators with different
parameters coexist. Per step it computes:

- the whole shuttle force ``F_D(u, V_I, V_II, xi) - F_res(u)``, the membrane force of the
  calibrated elastomer (:class:`bistable_robot.physics.dea_kernel.ScalarDEA`) at the voltages the
  sectors have *reached*, minus the links' force from the precomputed elliptic-integral
  lookup (:class:`bistable_robot.physics.bidea.BiDEA`), returned as the bias;
- in the same pass, the rates of every other state, written into ``act_dot``: the two sector
  voltages and the three pad voltages, which the high-voltage drive charges at its current
  limit and bleeds (:mod:`bistable_robot.physics.drive`); the ``4 N`` internal stretches ``xi`` of the
  membrane's N Maxwell branches; and the pads' adhesion levels, following ``(V / V_ref)**n``
  of their own voltage with the engage or release time constant of :mod:`bistable_robot.physics.pad`
  (the release time the scene's substrate's where it has one, :meth:`RobotDesign.pads_on`).
  Each rate is the one whose Euler step is the state's exact update over the step (the drive's
  ramp and exponential, the pads' lag) or, for a branch, its exponential update linearised
  about the relaxed state (stiff branches, ``tau`` near the timestep, stay stable). MuJoCo
  calls the bias after it has computed every actuator's ``act_dot``, so those writes are
  what it integrates.

The pads' actuators have a user bias too, served by the same callback (it dispatches on the
actuator id, :meth:`Simulator._pad_gap_bias`): MuJoCo's adhesion actuator pulls with
``gain * level`` whatever the distance of the pad's contacts, and the bias takes off what the
air gap removes, so the force is ``gain * level`` times the mean of
:func:`bistable_robot.physics.pad.gap_factor` over the pad's contacts (their distances, read from
``data.contact``; the pairs detect contacts up to 0.5 mm away). In contact the bias is zero.

``settings.callback="compiled"`` steps the same law as C instead (:mod:`bistable_robot.sim.compiled`,
``law.c``): MuJoCo calls it with no Python in between; its parameters are written once into a
custom numeric of the model this simulator compiles, and its trajectories are the Python
callback's bit for bit. Both record the shuttle's travel in ``userdata`` at every step, so a
gait run gives MuJoCo the steps between samples in one call (:func:`simulate`).

The callback reads and writes only the ``MjData`` it is given: a step is a function of
``(model, data)`` alone, so ``mujoco.rollout`` on several threads, a second ``MjData`` or a
restored state step exactly as the simulator does. After construction the one write to the
model is its timestep, by :meth:`Simulator.step` between steps: set to the coarse step for a
coarse call and back to the fine one after it (the laws read the step from the model at every
step), so the model outside a step is the one built. The whole robot state (joints, membrane,
pad charge) lives in MjData: reset, saved and restored with it. The shuttle joint coordinate
``q`` is the actuator coordinate ``u`` of :mod:`bistable_robot.physics.dea` (0 at the bonded position,
positive the way Sector II pushes, which is the robot's +x, its crawl direction).

A run raises :class:`~bistable_robot.util.errors.SimulationError` instead of returning numbers
when the state stops being finite, the shuttle leaves the links' lookup range or MuJoCo
reports a warning.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from bistable_robot.model.design import RobotDesign
from bistable_robot.model.scenes import (
    BENCHES,
    SCENARIOS,
    RunInputs,
    SimSettings,
    inputs_of_run,
    scene_substrate,
    unknown_name,
)
from bistable_robot.physics import dea
from bistable_robot.physics.dea_kernel import ScalarDEA
from bistable_robot.physics.gait import PAPER_ACTUATOR_VOLTAGE_V, Gait, Voltages
from bistable_robot.sim import compiled, mjcb
from bistable_robot.sim.model_builder import LAW_NUMERIC, PADS, SECTOR_VOLTAGE_STATES, build_model
from bistable_robot.util.checks import require_bool
from bistable_robot.util.errors import SimulationError

# The installed models folder. Named by string: bistable_robot.models is a folder beside the
# package (installed into it), which the import rule's graph cannot see as one of its modules.
MODELS_DIR = Path(str(resources.files("bistable_robot.models"))).resolve()

ACTUATOR_REFERENCE_V = PAPER_ACTUATOR_VOLTAGE_V
"""Sector voltage (V) at shuttle (or ``sector_i``) control 1."""


LINK_STOP_FORCE_N = 0.5
"""Link force (N) past the outer stable states (a1, a5) at which the shuttle meets a joint
limit, and beyond which the links' force is held at this value. There the links are pulled in
tension (past a1) or run taut (past a5), 3-10 kN/m stiff: an explicit user force that stiff
diverges at a 0.25 ms step for the 0.1 g shuttle (dt_crit = 2 sqrt(m / k) = 0.2-0.3 ms),
while a joint limit is solved implicitly. 0.5 N is 2.8 times the membrane's blocked force at
4 kV (0.18 N), so no quasi-static state reaches a stop; only a snap's overshoot does."""

MAX_HEIGHT_M = 1e-3
"""Largest frame height change (m) from the home pose, along the substrate normal, before the
robot counts as off the substrate: twice the pads' 0.5 mm contact-detection gap (robot_core.xml
``pad_contact``). Beyond the gap a pad has no contact, and MuJoCo's adhesion acts only on
contacts, so nothing can pull the robot back. Margin, measured with the Fig. 9c gait at 0.5
and 1 Hz over 4 cycles in every scenario at the default settings: at most 45 um (the horizontal
scenes, the pads' springs settling), so a margin of 22. (Before the membrane's loss, the
horizontal-paper robot with its pads off bounced to 0.70 mm, a contact artefact of the ringing
shuttle: ``models/README.md``.)"""

MAX_TILT_RAD = 0.04
"""Largest tilt (rad) of the frame's normal from the substrate normal: at 0.04 rad an outer pad
centre, 25 mm from the frame centre, is 1 mm off its seat, again twice the contact gap. Margin
(same runs as :data:`MAX_HEIGHT_M`): at most 0.23 mrad (horizontal paper, 0.5 Hz), a margin of
170."""

MAX_DROP_M = 0.01
"""Scenes with gravity in the substrate plane (the wall of the vertical scenes): largest drop
(m) of the frame along the in-plane gravity below the highest point it has reached before the
robot counts as fallen. A robot with no adhesion presses nothing on a wall, so it does not leave
the wall's plane in this model (gravity is parallel to it): it slides down it at about g, and
only the drop tells. Margin (same runs as :data:`MAX_HEIGHT_M`), the drop below the sinking
highest point (:data:`SLIP_SPEED_M_S`): at most 0.22 mm (vertical payload scene), a margin of 45;
the frame's own recoil from the shuttle, (m_moving / M) times the stroke, is under 0.3 mm. A
gait that loses on the wall (an ideal voltage source, ``docs/crawl_report.md``'s
``ideal-drive``) slides back up to 6.6 mm in a slip at 1 Hz without being called a fall. With
all pads off the robot drops 10 mm in sqrt(2 x 0.01 m / g) = 45 ms (46 ms with the sinking of
:data:`SLIP_SPEED_M_S`)."""

SLIP_SPEED_M_S = 0.01
"""The highest point that :data:`MAX_DROP_M` counts from sinks at this speed (m/s), so a climber
that slides back steadily (a gait that loses, such as an ideal voltage source's: about -2 mm/s,
slips up to 6.6 mm in ``docs/crawl_report.md``) is reported as crawling backward
(``slid_back``), however long the run, and only a faster descent is a fall: 10 mm/s, three times
the fastest crawl of the model or the paper (3.4 mm/s), reached by a free fall within 1 ms."""

SUBSTRATE_HALF_SIZE_M = 0.5
"""Half-size (m) of every scene's square substrate plane (``substrate`` geom); a frame centre
beyond it, in the plane, has slid off it."""


def scene_path(scenario: str):
    """Absolute path of the scene file of ``scenario`` (a name of SCENARIOS or BENCHES)."""
    scenes = SCENARIOS | BENCHES
    if scenario not in scenes:
        raise unknown_name("scenario", scenario, scenes)
    return MODELS_DIR / scenes[scenario]


def _contiguous(what: str, indices: tuple[int, ...]) -> slice:
    """The slice of consecutive ``indices`` (the model's layout, robot.xml, guarantees them)."""
    if list(indices) != list(range(indices[0], indices[0] + len(indices))):
        raise ValueError(f"{what} {indices} are not consecutive; robot.xml must declare the pads together")
    return slice(indices[0], indices[0] + len(indices))


def _charged(volts: float, command: float, ramp: float, decay: float) -> float:
    """A drive's voltage after one step toward ``command`` (same units): up by ``ramp`` and no
    further than the command, or down by the factor ``decay`` and no further than the
    command (:func:`bistable_robot.physics.drive.voltage_after`, on floats)."""
    if volts < command:
        volts += ramp
        return command if volts > command else volts
    if volts > command:
        volts *= decay
        return command if volts < command else volts
    return volts


@functools.lru_cache(maxsize=64)
def _edge_free_steps(gait: Gait, fine_s: float) -> int:
    """Fine steps fewer than ``gait``'s shorter phase (at least 1): in so many steps each of its
    voltages changes at most once. Cached: the stepping loop asks once per ``mj_step`` call."""
    shorter_phase_s = min(gait.phase_split, 1.0 - gait.phase_split) * gait.period_s
    return max(1, math.ceil(shorter_phase_s / fine_s) - 1)


class Simulator:
    """One robot in one scene, stepped with its callback installed.

    Args:
        scenario: A name of :data:`SCENARIOS` or :data:`BENCHES`.
        design: The robot (:class:`~bistable_robot.model.design.RobotDesign`); default
            :func:`~bistable_robot.model.design.calibrated_design`.
        settings: The numerical settings (:class:`~bistable_robot.model.scenes.SimSettings`);
            default the scene's.
        membrane: Include the membrane's force (False: the mechanism alone, Fig. 4b).
        links: Include the links' force (False: the I-DEA, the membrane on a bare frame with
            the shuttle offset ``design.actuator.bonded_offset_m``).
        inputs: The run's inputs once checked (:func:`~bistable_robot.model.scenes.run_inputs`
            of ``scenario``), from a caller that checked them itself (``simulate``, ``render``,
            the viewer, the env): taken as they are, with no ``design``, ``settings`` or
            overrides beside them.
        **overrides: Design fields (dotted paths or unique leaf names, e.g. ``bias_m``) and
            settings fields applied on top of ``design`` and ``settings``
            (:func:`bistable_robot.model.scenes.run_inputs` checks them).

    Use as a context manager, or call :meth:`close`, to release the callback.
    """

    def __init__(
        self,
        scenario: str,
        *,
        design: RobotDesign | None = None,
        settings: SimSettings | None = None,
        membrane: bool = True,
        links: bool = True,
        inputs: RunInputs | None = None,
        **overrides,
    ):
        inputs = inputs_of_run(
            scenario, inputs=inputs, design=design, settings=settings, overrides=overrides, gait=False
        )
        self.scenario, self.design, self.settings = scenario, inputs.design, inputs.settings
        self._membrane, self._links = require_bool("membrane", membrane), require_bool("links", links)
        self._check_links_can_stop()
        stops = self._set_up_law()
        self._compiled = self._compiled_law()
        self.callback = "compiled" if self._compiled else "python"
        """The callback that steps this simulator: ``settings.callback``, or ``"python"`` where
        the compiled law was asked for and could not be had (a warning said why)."""
        self.model = build_model(
            scene_path(scenario), self.design, self.settings, shuttle_range_m=stops, law_size=self._law_size()
        )
        self.data = mujoco.MjData(self.model)
        self._views = (self.data.qpos, self.data.ctrl, self.data.act, self.data.act_dot, self.data.userdata)
        self._qvel = self.data.qvel
        self._resolve_addresses()
        self._opt = self.model.opt  # a view of the model's options, made once
        self._voltages = None
        self._factors = {}  # the update factors per timestep (_update_factors)
        self.plan = inputs.plan
        """The run's steps (:class:`~bistable_robot.model.scenes.StepPlan`): :meth:`advance` takes the
        coarse step away from the commands' changes."""
        self._coarse_s = self.plan.coarse_s
        self._install_callback()
        self.reset()

    def _check_links_can_stop(self) -> None:
        """The links need their axial stretch: the shuttle's stops lie past the stable states."""
        if self._links and not self.design.assembly.axial_stretch:
            raise ValueError(
                "assembly.axial_stretch=False (inextensible links, the paper's model) has no force past "
                "the stable states, where the simulator's shuttle stops are; the simulator needs "
                "axial_stretch=True (the quasi-static bidea and mechanism modules take either)"
            )

    def _set_up_law(self) -> tuple[float, float] | None:
        """The actuator law's pieces (membrane kernel, links' lookups and their ranges) as the
        callback reads them; returns the shuttle's stops (m of travel u), None without the links."""
        self.actuator = self.design.bidea(
            lookup_points=self.settings.lookup_points, lookup_interpolation=self.settings.lookup_interpolation
        )
        # The pads as they hold on this scene's substrate: its release time where it has one.
        self.pad = self.design.pads_on(scene_substrate(self.scenario))
        # The I-DEA (no links) is the same membrane with the shuttle where the design puts it.
        membrane_geometry = self.actuator.membrane_geometry if self._links else self.design.actuator
        self._kernel = ScalarDEA(self.actuator.material, membrane_geometry)
        self._kernel_states = dea.state_size(self.actuator.material)
        self._pad_exponent = self.pad.voltage_exponent
        self._lookup = self.actuator.lookup
        # The membrane's line load on the links: q = this * F_D (N/m per N), 0 with the
        # membrane on the shuttle alone, and then the unloaded 1-D table serves.
        self._load_per_force = self.actuator.load_per_membrane_force if self._links else 0.0
        self._loaded = self.actuator.loaded_lookup if self._load_per_force else None
        self._q_low, self._q_high = self._loaded.load_range if self._loaded else (0.0, 0.0)
        self._d_bonded = self.actuator.bonded_displacement_m
        self._direction = self.actuator.direction
        self._d_low, self._d_high = self._lookup.displacement_range
        if not self._links:
            return None
        stops = self.actuator.travel_to_force_m(LINK_STOP_FORCE_N)
        # Past the stops the links' force is held at its stop value: the limit does the
        # stopping, and no stiff explicit force is left anywhere for a step to blow up on.
        self._d_stop_low, self._d_stop_high = sorted(self.actuator.mechanism_displacement(stops))
        return stops

    def _law_size(self) -> int:
        """Numbers the compiled law keeps in the model (0 for the Python callback)."""
        if not self._compiled:
            return 0
        pieces = self._lookup._coef
        return compiled.law_size(len(self.actuator.material.branches), len(pieces), len(pieces[0]))

    def _resolve_addresses(self) -> None:
        """The model's names resolved to ids and addresses, once."""
        model = self.model
        self._shuttle_id = model.actuator("shuttle").id
        self._sector_i_id = model.actuator("sector_i").id
        self._act = int(model.actuator_actadr[self._shuttle_id])
        self._xi = slice(
            self._act + SECTOR_VOLTAGE_STATES, self._act + SECTOR_VOLTAGE_STATES + self._kernel_states
        )
        self._q = int(model.jnt_qposadr[model.joint("shuttle_slide").id])
        self._frame_x = int(model.jnt_qposadr[model.joint("frame_free").id])
        self._frame_vx = int(model.jnt_dofadr[model.joint("frame_free").id])
        self._dq = int(model.jnt_dofadr[model.joint("shuttle_slide").id])
        self._pad_ids = tuple(model.actuator(f"pad_{name}_adhesion").id for name in PADS)
        self._pad_ctrl_slice = _contiguous("pad actuator ids", self._pad_ids)
        # Each pad's activations are (voltage reached, adhesion level), the pads one after another.
        pad_act = [int(model.actuator_actadr[i]) + k for i in self._pad_ids for k in range(2)]
        self._pad_act_slice = _contiguous("pad activation addresses", tuple(pad_act))
        # The pads' user biases (the air gap's share of the force, _pad_gap_bias): per pad
        # actuator id, the pad's slot (front, middle, rear), the address of its level (the last
        # activation, the one MuJoCo multiplies by the gain) and that gain, read from the model;
        # and per pad collision geom, its slot. MuJoCo computes the biases in actuator id order:
        # the shuttle's, which computes the pads' gap factors, must come before theirs.
        if not self._shuttle_id < min(self._pad_ids):
            raise ValueError(
                "robot.xml must declare the shuttle actuator before the pads' (their biases read its pass)"
            )
        self._pad_bias = {
            i: (
                k,
                int(model.actuator_actadr[i] + model.actuator_actnum[i] - 1),
                float(model.actuator_gainprm[i, 0]),
            )
            for k, i in enumerate(self._pad_ids)
        }
        self._pad_geoms = tuple(model.geom(f"pad_{name}_geom").id for name in PADS)
        self._pad_slot = {geom: k for k, geom in enumerate(self._pad_geoms)}
        self._gap_scratch = {}  # mjData address -> _gap_means of its present actuation pass
        self._gap_rate = self.pad.gap_decay_rate_per_m
        self._frame_body = model.body("frame").id

    def _install_callback(self) -> None:
        """Register this simulator's law for its model: the compiled one with its numbers
        written into the model (the model's one write, before anything steps it), or the
        Python bias."""
        if self._compiled:
            law = self.model.numeric(LAW_NUMERIC)
            law.data[:] = self._law_numbers()
            self._handle = mjcb.register(self.model, compiled_bias=self._compiled)
        else:
            self._handle = mjcb.register(self.model, bias=self._shuttle_force)

    def _compiled_law(self):
        """The loaded compiled law if ``settings.callback`` asks for it and this law has a twin
        there; else None, with a one-line warning when it was asked for."""
        if self.settings.callback != "compiled":
            return None
        try:
            if self._load_per_force:
                raise compiled.CompiledLawUnavailable(
                    "the compiled law has no loaded links (assembly.membrane_on_links)"
                )
            return compiled.load()
        except compiled.CompiledLawUnavailable as why:
            warnings.warn(f"callback='compiled' is not available: {why}; stepping with the Python callback",
                          compiled.CompiledLawWarning, stacklevel=3)  # fmt: skip
            return None

    def _law_numbers(self) -> list[float]:
        """This simulator's law in the compiled law's layout (:func:`compiled.law_numbers`)."""
        kernel, material = self._kernel, self.actuator.material
        lp, j_a, j_b, mu_a, lz, eps, breakdown, branches = kernel._constants
        stops = (self._d_stop_low, self._d_stop_high) if self._links else (0.0, 0.0)
        return compiled.law_numbers(
            membrane=self._membrane,
            links=self._links,
            addresses={
                "Q_ADR": self._q,
                "ACT_ADR": self._act,
                "SECTOR_I_CTRL": self._sector_i_id,
                "SHUTTLE_CTRL": self._shuttle_id,
                "PAD_CTRL": self._pad_ctrl_slice.start,
                "PAD_ACT": self._pad_act_slice.start,
                "USERDATA": 0,
                **{f"PAD_GEOM{k}": geom for k, geom in enumerate(self._pad_geoms)},
            },
            drive=self.design.drive,
            pad=self.pad,
            actuator_reference_v=ACTUATOR_REFERENCE_V,
            kernel_constants={
                "PRESTRETCH": lp,
                "LOCKING_A": j_a,
                "LOCKING_B": j_b,
                "MU_A": mu_a,
                "THICKNESS": lz,
                "PERMITTIVITY": eps,
                "BREAKDOWN": breakdown,
                "LENGTH_I": kernel._l_i0,
                "LENGTH_II": kernel._l_ii0,
                "WIDTH": kernel._width,
            },
            branches=[
                (mu, rate, tau) for (mu, rate), (_, tau) in zip(branches, material.branches, strict=True)
            ],
            lookup_breaks=self._lookup._breaks,
            lookup_coefficients=self._lookup._coef,
            links_range={
                "D_BONDED": self._d_bonded,
                "DIRECTION": self._direction,
                "D_LOW": self._d_low,
                "D_HIGH": self._d_high,
                "STOP_LOW": stops[0],
                "STOP_HIGH": stops[1],
            },
        )

    # --- callbacks (hot path: floats only) -------------------------------------------------

    def _update_factors(self, timestep_s: float) -> tuple:
        """What makes MuJoCo's Euler step of each state its exact update over ``timestep_s``.

        ``(engage, release)``: ``1 - exp(-dt / tau)`` of the pads' lag; ``(sector_ramp,
        sector_decay, pad_ramp, pad_decay)``: the drive's charge per step (in control units)
        and bleed factor ``exp(-dt / (R C))``; and per membrane state ``tau_k (1 - exp(-dt /
        tau_k)) / dt``, the factor that turns branch k's rate into its exponential update
        (stiff branches, tau_k near dt, stay exact). Made once per timestep a run takes (the
        fine and the coarse step)."""
        factors = self._factors.get(timestep_s)
        if factors is None:
            dt, drive, pad = timestep_s, self.design.drive, self.pad
            pad_capacitance = drive.pad_capacitance_for(pad.area_ratio)
            branch = [-tau * math.expm1(-dt / tau) / dt for _, tau in self.actuator.material.branches]
            factors = self._factors[timestep_s] = (
                tuple(-math.expm1(-dt / tau) for tau in (pad.engage_time_s, pad.release_time_s)),
                (
                    drive.current_limit_a / drive.sector_capacitance_f * dt / ACTUATOR_REFERENCE_V,
                    math.exp(-dt / drive.sector_fall_time_s),
                    drive.current_limit_a / pad_capacitance * dt / pad.reference_voltage_v,
                    math.exp(-dt / drive.pad_fall_time_s(pad.area_ratio)),
                ),
                [f for f in branch for _ in range(4)],
            )
        return factors

    def _gap_means(self, d) -> list:
        # Per pad (front, middle, rear), the mean of pad.gap_factor over the contacts MuJoCo's
        # adhesion actuator acts on (those of the pad's body, the inactive ones within the
        # pairs' detection gap included: exclude 0 or 1), None without any; g each contact's
        # distance, 0 while touching. One pass over the contacts in the order MuJoCo lists them
        # (law.c sums each pad's in the same order, so the means are the same bits).
        contacts = d.contact
        dists, excludes = contacts.dist.tolist(), contacts.exclude.tolist()
        geoms = contacts.geom1.tolist(), contacts.geom2.tolist()
        if (not dists or max(dists) <= 0.0) and (not excludes or max(excludes) <= 1):
            # Every contact touching (the crawl's usual step): each factor is 1, and so each
            # mean (a sum of ones over their count), where the pad has a contact at all.
            present = set(geoms[0]).union(geoms[1])
            return [1.0 if geom in present else None for geom in self._pad_geoms]
        slot = self._pad_slot
        totals, counts = [0.0, 0.0, 0.0], [0, 0, 0]
        for g1, g2, dist, exclude in zip(*geoms, dists, excludes, strict=True):
            k = slot.get(g1)
            if k is None:
                k = slot.get(g2)
            if k is not None and exclude <= 1:
                totals[k] += math.exp(-self._gap_rate * dist) if dist > 0.0 else 1.0
                counts[k] += 1
        return [t / n if n else None for t, n in zip(totals, counts, strict=True)]

    def _pad_gap_bias(self, d, i) -> float:
        # A pad's user bias: what the air gap takes off its adhesion force gain * level, which
        # MuJoCo divides equally among the pad's contacts: the force left is gain * level times
        # the mean gap factor of those contacts (_gap_means). In contact every factor is 1 and
        # the bias zero, so the force is gain * level to the bit; with no contact within the gap
        # the actuator moves nothing and its reported force is 0. The means are those the
        # shuttle's bias computed in this same actuation pass (MuJoCo computes the actuators'
        # biases in id order, the shuttle's first: _resolve_addresses checks it), from this d.
        k, level_adr, gain = self._pad_bias[i]
        mean = self._gap_scratch[d._address][k]
        force = gain * d.act[level_adr].item()
        return (mean - 1.0) * force if mean is not None else -force

    def _shuttle_force(self, m, d, i) -> float:
        if i != self._shuttle_id:
            return self._pad_gap_bias(d, i)
        # The pads' gap factors, once for the three pads' biases that follow in this pass.
        self._gap_scratch[d._address] = self._gap_means(d)
        # The shuttle's user bias: MuJoCo calls it after every act_dot is computed
        # (mj_fwdActuation), so this one call evaluates the whole shuttle force, which it
        # returns, and writes the rates of the drive's, the membrane's and the pads' states,
        # which MuJoCo then integrates: one Python call per step (a C-to-Python call costs
        # about 1.3 us). It touches only d, never the model. This simulator's own data goes
        # through views made once (each d.qpos access builds a new array object), as Python
        # floats (numpy scalar arithmetic would double the kernel's cost); any other MjData of
        # this model goes the general way, with the same arithmetic.
        qpos, ctrl, act, act_dot, travel = (
            self._views if d is self.data else (d.qpos, d.ctrl, d.act, d.act_dot, d.userdata)
        )
        u = qpos[self._q].item()
        a = self._act
        dt = self._opt.timestep  # m is self.model: the callback is registered for it alone
        (engage, release), (sector_ramp, sector_decay, pad_ramp, pad_decay), branch = self._update_factors(dt)
        # The force reads the voltages the sectors have reached, not the commands.
        v_i, v_ii = act[a].item(), act[a + 1].item()
        force, rates = self._kernel.force_and_rates(
            u, v_i * ACTUATOR_REFERENCE_V, v_ii * ACTUATOR_REFERENCE_V, act[self._xi].tolist()
        )
        act_dot[a] = (_charged(v_i, ctrl[self._sector_i_id].item(), sector_ramp, sector_decay) - v_i) / dt
        act_dot[a + 1] = (
            _charged(v_ii, ctrl[self._shuttle_id].item(), sector_ramp, sector_decay) - v_ii
        ) / dt
        act_dot[self._xi] = [r * f for r, f in zip(rates, branch, strict=True)]
        # Pads: (voltage, level) each. The voltage charges and bleeds like a sector's; the level
        # relaxes toward (V / V_ref)^n of the voltage reached, engage or release rate
        # (pad.adhesion_level_step_rate); as whole slices (the pads' controls and activations
        # are contiguous), a third of the cost of element-wise access.
        exponent = self._pad_exponent
        states = act[self._pad_act_slice].tolist()
        rates = []
        for command, volts, level in zip(
            ctrl[self._pad_ctrl_slice].tolist(), states[0::2], states[1::2], strict=True
        ):
            target = volts**exponent
            rates.append((_charged(volts, command, pad_ramp, pad_decay) - volts) / dt)
            rates.append((target - level) * (engage if target > level else release) / dt)
        act_dot[self._pad_act_slice] = rates
        # The shuttle's travel since the run last set it (travel_m): a cycle's stroke without
        # a Python look at every step.
        if u < travel[0]:
            travel[0] = u
        if u > travel[1]:
            travel[1] = u
        if not self._membrane:
            force = 0.0
        if self._links:
            mech = self._d_bonded + self._direction * u
            if not self._d_low <= mech <= self._d_high:
                raise SimulationError(
                    f"t={d.time:.6g} s: shuttle at u={u:.6g} m (mechanism d={mech:.6g} m) left the "
                    f"links' lookup range [{self._d_low:.6g}, {self._d_high:.6g}] m "
                    f"(timestep {m.opt.timestep:g} s)"
                )
            held = min(max(mech, self._d_stop_low), self._d_stop_high)
            if self._loaded is None:
                force -= self._direction * self._lookup.force_unchecked(held)
                return force
            load = self._load_per_force * force
            if not self._q_low <= load <= self._q_high:
                raise SimulationError(
                    f"t={d.time:.6g} s: the membrane's line load on the links, {load:.6g} N/m, left "
                    f"the loaded table's range [{self._q_low:.6g}, {self._q_high:.6g}] N/m"
                )
            force -= self._direction * self._loaded.force_unchecked(held, load)
        return force

    # --- state ------------------------------------------------------------------------------

    def reset(self) -> None:
        """Home keyframe, membrane relaxed at the bonded state, pads released."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        self.data.act[self._xi] = self.actuator.material.prestretch
        self._voltages = None  # the next apply() sets every control
        self.tick = 0
        """Fine steps (``plan.fine_s``) since :meth:`reset`: a coarse step counts its ratio."""
        self.physics_steps = 0
        """Physics steps taken since :meth:`reset`, fine and coarse: what a run cost."""
        self._window_end = 0  # the tick up to which advance() keeps the fine step
        self._commanded = None  # the voltages advance() last commanded
        mujoco.mj_forward(self.model, self.data)
        self._reset_substrate_reference()

    # --- leaving the substrate -----------------------------------------------------------------

    def _reset_substrate_reference(self) -> None:
        """The substrate's frame and the home pose that :meth:`off_substrate` measures from."""
        model, data = self.model, self.data
        # Views made once into this data's pose of the frame (each data.xpos access builds
        # a new array object): off_substrate runs after every step of a run.
        self._frame_pose = (data.xpos[self._frame_body], data.xmat[self._frame_body])
        substrate = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "substrate")
        if substrate < 0:
            self._substrate = None
            return
        rot = data.geom_xmat[substrate].reshape(3, 3)  # columns: the plane's axes, normal last
        normal = rot[:, 2]
        gravity = np.asarray(model.opt.gravity, dtype=float)
        in_plane = gravity - (gravity @ normal) * normal
        g_norm = float(np.linalg.norm(in_plane))
        # "Up the wall": against the in-plane part of gravity, where there is one (vertical
        # scenes); a horizontal floor has none and no drop to measure.
        up = -in_plane / g_norm if g_norm > 1e-9 * max(1.0, float(np.linalg.norm(gravity))) else None
        origin = data.geom_xpos[substrate]
        home = data.xpos[self._frame_body]
        # Python floats: numpy calls on 3-vectors would cost more than the arithmetic.
        self._substrate = tuple(tuple(float(c) for c in v) for v in (origin, rot[:, 0], rot[:, 1], normal))
        self._up = None if up is None else tuple(float(c) for c in up)
        self._home_height = float((home - origin) @ normal)
        self._highest_up = 0.0 if up is None else float(home @ up)
        self._highest_time_s = float(data.time)

    @property
    def frame_tilt_rad(self) -> float:
        """Angle (rad) between the frame's normal and the substrate normal (0 without a substrate)."""
        if self._substrate is None:
            return 0.0
        xmat = self._frame_pose[1].tolist()  # row-major: the frame's normal is entries 2, 5, 8
        n = self._substrate[3]
        cosine = xmat[2] * n[0] + xmat[5] * n[1] + xmat[8] * n[2]
        return math.acos(min(1.0, max(-1.0, cosine)))

    def off_substrate(self) -> str | None:
        """Why the robot has left the substrate, or None while it has not.

        The one test of leaving the substrate, for every scene (``simulate`` and the gymnasium
        env both call it): the frame's height along the substrate normal has changed by more
        than :data:`MAX_HEIGHT_M` since the home pose (lost contact), the frame tilts more than
        :data:`MAX_TILT_RAD` (flipped), its centre is beyond :data:`SUBSTRATE_HALF_SIZE_M` in
        the plane (slid off), or, where gravity has a component in the plane (the vertical
        scenes' wall), it has dropped more than :data:`MAX_DROP_M` below the highest point it
        reached since :meth:`reset`, that point sinking at :data:`SLIP_SPEED_M_S` (fell down the
        wall, faster than any gait slides back). The substrate's plane, normal and
        the in-plane "up" come from the scene's ``substrate`` geom and gravity.

        Reads the frame's pose from MuJoCo's last kinematics pass, which ``mj_step`` runs at
        the start of a step: after a step the pose is one timestep old. The highest point is
        updated on each call, so call it after every step (or at a fixed interval) to follow a
        climb.

        Raises:
            SimulationError: The frame has sunk more than :data:`MAX_HEIGHT_M` into the
                substrate: no physical state gets there, only a step that blew up the contacts.
        """
        if self._substrate is None:  # a scene without a substrate has nothing to leave
            return None
        origin, axis_1, axis_2, normal = self._substrate
        x, y, z = self._frame_pose[0].tolist()
        rx, ry, rz = x - origin[0], y - origin[1], z - origin[2]
        height = rx * normal[0] + ry * normal[1] + rz * normal[2] - self._home_height
        if height > MAX_HEIGHT_M:
            return (
                f"lost contact: the frame is {height * 1e3:.3g} mm above its home height along the "
                f"substrate normal (limit {MAX_HEIGHT_M * 1e3:g} mm)"
            )
        if height < -MAX_HEIGHT_M:  # no physical state gets there: the contacts gave way
            raise SimulationError(
                f"t={self.data.time:.6g} s: the frame sank {-height * 1e3:.3g} mm into the substrate "
                f"(limit {MAX_HEIGHT_M * 1e3:g} mm): the contacts failed ({self.settings_text()})"
            )
        tilt = self.frame_tilt_rad
        if tilt > MAX_TILT_RAD:
            return f"flipped: the frame tilts {tilt:.3g} rad off the substrate normal (max {MAX_TILT_RAD:g})"
        in_plane = max(
            abs(rx * axis_1[0] + ry * axis_1[1] + rz * axis_1[2]),
            abs(rx * axis_2[0] + ry * axis_2[1] + rz * axis_2[2]),
        )
        if in_plane > SUBSTRATE_HALF_SIZE_M:
            return (
                f"slid off the substrate: the frame centre is {in_plane:.3g} m from its centre "
                f"(half-size {SUBSTRATE_HALF_SIZE_M:g} m)"
            )
        up = self._up
        if up is not None:
            level = x * up[0] + y * up[1] + z * up[2]
            now = self.data.time
            sunk = self._highest_up - SLIP_SPEED_M_S * max(0.0, now - self._highest_time_s)
            self._highest_up, self._highest_time_s = max(sunk, level), now
            drop = self._highest_up - level
            if drop > MAX_DROP_M:
                return (
                    f"fell: the frame dropped {drop * 1e3:.3g} mm down the wall below the highest point it "
                    f"reached (limit {MAX_DROP_M * 1e3:g} mm; that point sinks {SLIP_SPEED_M_S * 1e3:g} mm/s)"
                )
        return None

    # --- readings ---------------------------------------------------------------------------

    @property
    def frame_x_m(self) -> float:
        """Frame position along the crawl axis (m)."""
        return float(self.data.qpos[self._frame_x])

    @property
    def shuttle_u_m(self) -> float:
        """Shuttle displacement from its bonded position relative to the frame (m)."""
        return float(self.data.qpos[self._q])

    @property
    def frame_vx_m_s(self) -> float:
        """Frame velocity along the crawl axis (m/s)."""
        return float(self.data.qvel[self._frame_vx])

    @property
    def shuttle_du_m_s(self) -> float:
        """Shuttle velocity relative to the frame (m/s)."""
        return float(self.data.qvel[self._dq])

    @property
    def pad_levels(self) -> tuple[float, float, float]:
        """Adhesion levels ``F_EA / F_EA(2.5 kV)`` of the front, middle and rear pads (-)."""
        return tuple(self.data.act[self._pad_act_slice][1::2].tolist())

    @property
    def sector_voltages_v(self) -> tuple[float, float]:
        """Voltages (V) Sectors I and II have reached (the drive's, not the commands)."""
        return tuple(v * ACTUATOR_REFERENCE_V for v in self.data.act[self._act : self._act + 2].tolist())

    @property
    def pad_voltages_v(self) -> tuple[float, float, float]:
        """Voltages (V) the front, middle and rear pads have reached."""
        ref = self.pad.reference_voltage_v
        return tuple(v * ref for v in self.data.act[self._pad_act_slice][0::2].tolist())

    def shuttle_forces_n(self) -> tuple[float, float]:
        """``(membrane_force_n, mechanism_force_n)`` on the shuttle in the present state (N).

        Both along +u: the membrane's force ``F_D`` at the sector voltages reached (0 without
        the membrane), and the links' force ``F_M`` (0 without the links), so that the shuttle
        actuator's force is ``membrane - mechanism``, what the per-step callback returns at this
        state. Computed from the callback's own kernels on this simulator's data, touching
        nothing: the callback is left as it is (its cost and every number it gives), and this
        copy is tested equal to MuJoCo's ``actuator_force`` (tests/show/test_trajectory.py). Past
        the shuttle stops the links' force is the held value, as in the callback; outside the
        lookup range, where the callback raises at the next step, the stop's value.

        Raises:
            ValueError: The membrane's law refuses the state (a network at its locking limit),
                as the callback would at the next step.
        """
        if self._compiled:
            return self._compiled.shuttle_forces_n(self.model, self.data)
        act = self.data.act
        u = self.data.qpos[self._q].item()
        a = self._act
        membrane = 0.0
        if self._membrane:
            v_i, v_ii = act[a].item() * ACTUATOR_REFERENCE_V, act[a + 1].item() * ACTUATOR_REFERENCE_V
            membrane, _ = self._kernel.force_and_rates(u, v_i, v_ii, act[self._xi].tolist())
        if not self._links:
            return membrane, 0.0
        held = min(max(self._d_bonded + self._direction * u, self._d_stop_low), self._d_stop_high)
        if self._loaded is None:
            return membrane, self._direction * self._lookup.force_unchecked(held)
        load = self._load_per_force * membrane
        return membrane, self._direction * self._loaded.force_unchecked(held, load)

    def apply(self, voltages: Voltages) -> None:
        """Set the controls from the four voltages (V): nothing but ``data.ctrl``.

        The controls are the commanded voltages (sectors / 4 kV, up to the design's
        ``max_sector_voltage_v``; pads / their reference
        voltage); the drive's charging and the pads' lag are applied by the callback from
        ``(ctrl, act)``.
        """
        ctrl = self.data.ctrl
        if voltages == self._voltages and ctrl.tolist() == self._ctrl_written:
            return  # per-step gaits repeat their voltages: nothing to redo (unless a restored
            # state, mj_setState, brought other controls back)
        sector_i, sector_ii, outer, middle = voltages
        top = self.design.max_sector_voltage_v
        for name, volts in (("sector_i", sector_i), ("sector_ii", sector_ii)):
            if not 0.0 <= volts <= top:
                raise ValueError(
                    f"{name}={volts!r} V is outside the allowed range [0, {top:g}] V "
                    "(the design's max_sector_voltage_v: its drive's rating and its membrane's breakdown)"
                )
        ctrl[self._sector_i_id] = sector_i / ACTUATOR_REFERENCE_V
        ctrl[self._shuttle_id] = sector_ii / ACTUATOR_REFERENCE_V
        p = self.pad
        for actuator_id, volts in zip(self._pad_ids, (outer, middle, outer), strict=True):
            if not 0.0 <= volts <= p.max_voltage_v:
                raise ValueError(
                    f"pad voltage {volts!r} V is outside the allowed range [0, {p.max_voltage_v:g}] V"
                )
            ctrl[actuator_id] = volts / p.reference_voltage_v
        self._voltages = tuple(voltages)
        self._ctrl_written = ctrl.tolist()

    def step(self, voltages: Voltages, nstep: int = 1, *, coarse: bool = False) -> None:
        """``nstep`` physics steps under ``voltages``; raises SimulationError if the state blows up.

        Each step is the fine step (``plan.fine_s``, the model's timestep), or with ``coarse``
        the coarse one (``plan.coarse_s``, which must be on); :attr:`tick` counts both in fine
        steps. Blowing up is: a non-finite state; MuJoCo resetting the data itself (it does so
        on a NaN or huge acceleration, which would otherwise restart the run silently at t = 0);
        or the actuator law refusing its inputs inside a callback (a ValueError or an
        arithmetic error there, or the compiled law's ``mujoco.FatalError``, means the state
        left the law's domain, not bad user input). The state is checked after the last of the
        ``nstep`` steps.
        """
        self.apply(voltages)
        data, before, opt = self.data, self.data.time, self._opt
        fine = opt.timestep
        if coarse:
            if not self._coarse_s:
                raise ValueError("coarse=True needs a coarse step (settings.coarse_timestep)")
            opt.timestep = self._coarse_s  # the laws read the step from the model, each step
        try:
            mujoco.mj_step(self.model, data, nstep)
        except (ValueError, ArithmeticError, mujoco.FatalError) as error:
            if isinstance(error, mujoco.FatalError) and str(error).startswith("t="):
                raise SimulationError(str(error)) from error  # the law's own SimulationError
            raise SimulationError(
                f"t={data.time:.6g} s: the actuator law failed inside a callback ({self.settings_text()}): "
                f"{error}"
            ) from error
        finally:
            opt.timestep = fine  # outside a step the model's timestep is the fine one
        self.tick += nstep * self.plan.coarse_ratio if coarse else nstep
        self.physics_steps += nstep
        # After a reset MuJoCo starts again from t = 0: the clock ends short of nstep steps on.
        if data.time < before + (nstep - 0.5) * (self._coarse_s if coarse else fine):
            raise SimulationError(
                f"t={before:.6g} s: MuJoCo reset the simulation after an unstable step "
                f"({self.settings_text()})"
            )
        qpos = self._views[0]
        if not (math.isfinite(qpos[self._frame_x]) and math.isfinite(qpos[self._q])):
            raise SimulationError(f"t={data.time:.6g} s: state not finite ({self.settings_text()})")

    def advance(
        self, command: Gait | Voltages | Callable[[float, Simulator], Voltages], until_tick: int
    ) -> Voltages:
        """One ``mj_step`` call toward fine step ``until_tick`` (:attr:`tick`), never past it.

        ``command`` is the gait (a pure function of time: the steps up to ``until_tick`` that
        give the same voltages go in one call), voltages held over the whole span (an env's
        action), or a controller asked once per step. The step is the fine one for
        ``plan.window_steps`` after any change of the commanded voltages (the gait's edges, a
        new action), else the coarse one where it fits before ``until_tick``; a coarse step
        never crosses a gait edge (the gait is read at the start of the last fine step it
        covers). With no coarse step (``plan.coarse_ratio`` 1) the steps are those of a
        fixed-step loop, bit for bit.

        Returns:
            The voltages the steps ran under.
        """
        tick, left = self.tick, until_tick - self.tick
        if left < 1:
            raise ValueError(f"until_tick={until_tick!r} must lie after the present tick {tick}")
        held = type(command) is Voltages
        voltages = command if held else command(self.data.time, self)
        if voltages != self._commanded:  # an edge: the fine step for the window after it
            self._commanded, self._window_end = voltages, tick + self.plan.window_steps
        ratio = self.plan.coarse_ratio
        coarse = ratio > 1 and tick >= self._window_end and left >= ratio
        span = ratio if coarse else 1
        if held:
            n = left // span
        elif isinstance(command, Gait):
            # Within _edge_free_steps each of the gait's voltages changes at most once, so equal
            # voltages at the start of the first and of the last fine step mean no edge between.
            longest = _edge_free_steps(command, self.plan.fine_s)
            in_window = ratio > 1 and not coarse and tick < self._window_end
            reach = min(left, self._window_end - tick) if in_window else left
            n = max(1, min(reach, longest) // span)
            if n * span > longest or (n * span > 1 and command(self._clock_after(n, span), self) != voltages):
                # An edge inside (or a coarse step longer than the gait's shorter phase): up to it
                # one fine step at a time.
                n, coarse, span = 1, False, 1
        else:
            n = 1
        self.step(voltages, n, coarse=coarse)
        return voltages

    def _clock_after(self, n: int, span: int) -> float:
        """MuJoCo's clock at the start of the last fine step of ``n`` steps of ``span`` fine steps
        each, added up the way MuJoCo adds it."""
        time_s, fine = self.data.time, self.plan.fine_s
        step = self._coarse_s if span > 1 else fine
        for _ in range(n - 1):
            time_s += step
        if span > 1:
            time_s += step - fine
        return time_s

    @property
    def unstable_u_m(self) -> float | None:
        """Shuttle displacement u (m) of the links' unstable state, the barrier a switch must
        pass; None without the links (the I-DEA has none)."""
        if not self._links:
            return None
        return float((self.actuator.equilibria["unstable_m"] - self._d_bonded) * self._direction)

    @property
    def travel_m(self) -> tuple[float, float]:
        """``(least, greatest)`` shuttle displacement u (m) that the steps since
        :meth:`reset_travel` have started from: the law records it at every step."""
        least, greatest = self._views[4].tolist()
        return least, greatest

    def run_to(
        self, command: Gait | Voltages | Callable[[float, Simulator], Voltages], until_tick: int
    ) -> str | None:
        """The gait loop that every run drives (``simulate``, ``render``, ``view``, the env's
        control period): steps of ``command`` (as :meth:`advance`) up to fine step
        ``until_tick``, the off-substrate test (:meth:`off_substrate`) after every ``mj_step``
        call. Returns why the robot left its
        substrate, the run stopped at that step (:attr:`tick` then short of ``until_tick``),
        or None once ``until_tick`` is reached; :attr:`commanded` holds the last voltages."""
        while self.tick < until_tick:
            self.advance(command, until_tick)
            fell = self.off_substrate()
            if fell is not None:
                return fell
        return None

    @property
    def commanded(self) -> Voltages | None:
        """The voltages the last :meth:`advance` ran under (None before the first)."""
        return self._commanded

    def reset_travel(self) -> None:
        """Start :attr:`travel_m` again from the present displacement."""
        self._views[4][:] = self.data.qpos[self._q]

    @property
    def integrator(self) -> str:
        """MuJoCo's integrator of this model, by lower-case name (``implicitfast``)."""
        return mujoco.mjtIntegrator(self.model.opt.integrator).name[len("mjINT_") :].lower()

    def settings_text(self) -> str:
        """``timestep ... s[, coarse ... s], integrator ...``, for error messages."""
        coarse = f", coarse {self._coarse_s:g} s" if self._coarse_s else ""
        return f"timestep {self.plan.fine_s:g} s{coarse}, integrator {self.integrator}"

    def check_warnings(self) -> None:
        """Raise SimulationError if MuJoCo has counted any warning since the last reset."""
        for kind, stat in enumerate(self.data.warning):
            if stat.number:
                raise SimulationError(
                    f"t={self.data.time:.6g} s: MuJoCo warning {mujoco.mjtWarning(kind).name} "
                    f"({stat.number} times, last info {stat.lastinfo}; {self.settings_text()})"
                )

    def close(self) -> None:
        """Release the callbacks of this simulator."""
        mjcb.unregister(self._handle)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def __getattr__(name: str):
    # ``simulate`` and ``Run`` live in bistable_robot.sim.rollout; this path forwards them for
    # one release (imported here on use: rollout imports this module).
    if name in ("simulate", "Run"):
        from bistable_robot.sim import rollout

        return getattr(rollout, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
