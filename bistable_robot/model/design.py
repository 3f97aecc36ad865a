"""One robot design, as data: every physical parameter of the robot and its scenes, SI units.

A :class:`RobotDesign` is a frozen tree of the physics modules' own parameter classes (the
mechanism's :class:`~bistable_robot.physics.mechanism.MechanismParams`, the membrane's
:class:`~bistable_robot.physics.elastomer.Elastomer`, the actuator's
:class:`~bistable_robot.physics.dea.DEAGeometry`, the pads'
:class:`~bistable_robot.physics.pad.PadParams`, the high-voltage :class:`~bistable_robot.physics.drive.Drive`)
plus the few groups that only the assembled robot has (:class:`Assembly`,
:class:`Substrates`, :class:`Bodies`, :class:`Scene`). Each class validates its own fields on
construction, so a design that exists is a valid one. The simulator builds its MuJoCo model
and its actuator law from one design (:mod:`bistable_robot.sim.model_builder`,
:mod:`bistable_robot.sim.simulator`); nothing physical is read from anywhere else.

Names are dotted paths derived from the dataclass fields (``"mechanism.link_width_m"``), never
kept by hand; a leaf name that occurs once in the tree may stand for its path
(``"link_width_m"``). Variants are made with :meth:`RobotDesign.replace`::

    design = calibrated_design().replace({"mechanism.link_width_m": 5e-4, "bias_m": 4.5e-3})

Designs are written and read as TOML (:meth:`RobotDesign.to_toml`, :func:`load_design`); a
file read back is the same design, bit for bit (floats are written by ``repr``).

Defaults are the priors (paper or literature, see each field's ``source`` metadata and
``docs/design.md``); :func:`calibrated_design` is the prior design with the fitted values of
``bistable_robot/data/calibration.json`` applied, the package's default robot.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import tomllib
import typing
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from bistable_robot.physics.bidea import BiDEA
from bistable_robot.physics.dea import DEAGeometry
from bistable_robot.physics.drive import Drive
from bistable_robot.physics.elastomer import Elastomer
from bistable_robot.physics.mechanism import MechanismParams
from bistable_robot.physics.pad import PadParams, Substrate, pad_on
from bistable_robot.util.checks import require_bool, require_in_range, unknown_name_error


def source(text: str) -> dict:
    """Field metadata naming where a default comes from (shown in ``docs/design.md``)."""
    return {"source": text}


BONDED_STATES = ("a1", "a5")


@dataclass(frozen=True)
class Assembly:
    """How the membrane sits on the mechanism, and how the links are modelled.

    Attributes:
        bonded_state: Mechanism state in which the membrane was bonded to the shuttle: "a5"
            (the paper's build, Sec. II-B) or "a1".
        axial_stretch: Links with axial stiffness (the simulator's) or inextensible (the
            paper's model, Eqs. 3-8).
        membrane_on_links: The membrane, bonded along the links, loads them with the sectors'
            tension difference (needs axial_stretch), or acts on the shuttle alone (the
            paper's F_D - F_M; the default): see :mod:`bistable_robot.physics.bidea`. Off by default:
            with the membrane's fast branches the loaded robot no longer falls, but fitted to
            the same data it crawls 1.08 mm/s at 1 Hz on paper and no pad release time gives
            it the paper's 3.33 (docs/loaded_links/validation.md).
    """

    bonded_state: str = field(default="a5", metadata=source("paper, Sec. II-B"))
    axial_stretch: bool = field(default=True, metadata=source("modelling choice"))
    membrane_on_links: bool = field(
        default=False,
        metadata=source(
            "modelling choice: off, the loaded model misses the crawl speed (docs/loaded_links); the "
            "paper, Sec. II-A, bonds the membrane to the links too"
        ),
    )

    def __post_init__(self):
        if self.bonded_state not in BONDED_STATES:
            raise ValueError(f"bonded_state={self.bonded_state!r} is unknown; allowed: {list(BONDED_STATES)}")
        object.__setattr__(self, "axial_stretch", require_bool("axial_stretch", self.axial_stretch))
        object.__setattr__(
            self, "membrane_on_links", require_bool("membrane_on_links", self.membrane_on_links)
        )
        if self.membrane_on_links and not self.axial_stretch:
            raise ValueError(
                "assembly.membrane_on_links=True needs assembly.axial_stretch=True (the loaded links "
                "are solved with their axial stiffness); set membrane_on_links=False as well for the "
                "paper's inextensible model"
            )


FRICTION_SUFFIX = "_friction_coefficient"
RELEASE_SUFFIX = "_release_time_s"
RELEASE_NOT_SET_S = 0.0
"""A substrate's release time that is not set (TOML has no null): the pads' own holds there, as
0 stands for "none" in the design's other optional lengths (``frame_inward_m``, ``kerf_loss_m``)."""


@dataclass(frozen=True)
class Substrates:
    """Per substrate of the scenes: the pad-on-substrate Coulomb friction coefficient (-) and
    the pads' release time on it (s).

    The release time is the residual charge's, which drains through the substrate's surface
    (docs/sources.md, Substrates): 0 (:data:`RELEASE_NOT_SET_S`) is not set, and the pads' own
    ``pads.release_time_s`` holds on that substrate. Paper keeps the pads' (fitted to the crawl
    on paper); acrylic, several decades more resistive at its surface, has the literature prior.
    """

    paper_friction_coefficient: float = field(
        default=0.40,
        metadata=source(
            "the acrylic prior, until calibrated: no sourced polyimide-on-paper value (the paper says "
            "only that paper's is the larger, Sec. III-C)"
        ),
    )
    acrylic_friction_coefficient: float = field(
        default=0.40, metadata=source("literature prior: polymer film on PMMA, 0.3-0.5")
    )
    paper_release_time_s: float = field(
        default=RELEASE_NOT_SET_S,
        metadata=source("not set (0): the pads' release_time_s, the one fitted to the crawl on paper"),
    )
    acrylic_release_time_s: float = field(
        default=0.18,
        metadata=source(
            "literature prior: geometric mean of 101-328 ms (IDE pads), not fitted; PMMA's surface "
            "resistivity (about 1e15 ohm) is 6-9 decades above paper's, so the charge drains slower"
        ),
    )

    def __post_init__(self):
        for name in self.names():
            friction = f"{name}{FRICTION_SUFFIX}"
            require_in_range(friction, getattr(self, friction), 0.0, 2.0, low_inclusive=False)
            release = getattr(self, f"{name}{RELEASE_SUFFIX}")
            try:
                require_in_range(f"{name}{RELEASE_SUFFIX}", release, 0.0, 60.0)
            except ValueError as error:
                raise ValueError(f"{error} (0: not set, the pads' release_time_s)") from None

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The substrates' names ("paper", "acrylic"), from the friction fields."""
        return tuple(
            f.name.removesuffix(FRICTION_SUFFIX)
            for f in dataclasses.fields(cls)
            if f.name.endswith(FRICTION_SUFFIX)
        )

    def release_time_on(self, name: str) -> float | None:
        """The pads' release time (s) on substrate ``name``, None where it is not set."""
        release = getattr(self, f"{self._known(name)}{RELEASE_SUFFIX}")
        return None if release == RELEASE_NOT_SET_S else release

    def substrate(self, name: str) -> Substrate:
        """The :class:`~bistable_robot.physics.pad.Substrate` called ``name`` ("paper", "acrylic")."""
        friction = getattr(self, f"{self._known(name)}{FRICTION_SUFFIX}")
        return Substrate(name, friction, "design", self.release_time_on(name))

    def _known(self, name: str) -> str:
        if name not in self.names():
            raise ValueError(f"substrate={name!r} is unknown; allowed: {list(self.names())}")
        return name


@dataclass(frozen=True)
class Bodies:
    """Masses of the rigid bodies (kg); the frame carries the rest of the robot's mass.

    Attributes:
        robot_mass_kg: Whole robot (paper: 1.8 g); the frame's mass is what remains after the
            shuttle and the three pads (:meth:`frame_mass_kg`).
        shuttle_mass_kg: The 8 x 8 x 1 mm PETG shuttle (81 mg at 1.27 g/cm3); the membrane is
            treated as massless.
    """

    robot_mass_kg: float = field(default=1.8e-3, metadata=source("paper, Sec. II (1.8 g)"))
    shuttle_mass_kg: float = field(default=8.0e-5, metadata=source("PETG volume, 1.27 g/cm3"))

    def __post_init__(self):
        require_in_range("robot_mass_kg", self.robot_mass_kg, 0.0, 0.1, low_inclusive=False)  # 100 g
        require_in_range(
            "shuttle_mass_kg", self.shuttle_mass_kg, 0.0, self.robot_mass_kg, low_inclusive=False
        )

    def frame_mass_kg(self, pad_mass_kg: float) -> float:
        """The frame's mass (kg): the robot less the shuttle and three pads of ``pad_mass_kg``."""
        frame = self.robot_mass_kg - self.shuttle_mass_kg - 3 * pad_mass_kg
        if frame <= 0.0:
            raise ValueError(
                f"robot_mass_kg={self.robot_mass_kg!r} leaves no mass for the frame after the shuttle "
                f"({self.shuttle_mass_kg:g} kg) and three pads of {pad_mass_kg:g} kg"
            )
        return frame


@dataclass(frozen=True)
class Scene:
    """What the scenes add to the robot.

    Attributes:
        payload_mass_kg: Mass hanging from the climber's rear edge in the payload scene (kg).
        gap_height_m: Clear height under the gap scene's ceiling (m); the robot is 1.2 mm thick.
    """

    payload_mass_kg: float = field(default=10e-3, metadata=source("paper, Sec. IV-C (10 g)"))
    gap_height_m: float = field(default=4e-3, metadata=source("paper, Sec. IV-B (4 mm gap)"))

    def __post_init__(self):
        require_in_range("payload_mass_kg", self.payload_mass_kg, 0.0, 0.1, low_inclusive=False)
        require_in_range("gap_height_m", self.gap_height_m, 1.3e-3, 0.1)


@dataclass(frozen=True)
class Limits:
    """What a robot to be cut must stay within: the design optimiser's constraints
    (``bistable_robot.studies.optimize``). They change no simulated run.

    Attributes:
        petg_yield_strain: Edge strain (-) at which a PETG link yields: the yield stress over
            the tensile modulus of the same datasheet. A link bent past it keeps a set and
            loses its bi-stability.
        min_link_width_m: Narrowest link (m, as drawn) the cutter makes: its kerf limit.
        cut_tolerance_m: How far (m) a cut link's width may land from its drawn width, either
            way: the span of a robust optimum and of the report's cut sensitivity.
    """

    petg_yield_strain: float = field(
        default=0.024,
        metadata=source(
            "NUDEC PETg sheet datasheet: tensile strength at yield 53 MPa over its 2200 MPa tensile "
            "modulus, ISO 527 (docs/sources.md, PETG)"
        ),
    )
    min_link_width_m: float = field(
        default=0.2e-3,
        metadata=source(
            "a CO2 laser's kerf in 1 mm PETG, about 0.2 mm: no narrower link (docs/sources.md, PETG)"
        ),
    )
    cut_tolerance_m: float = field(
        default=0.05e-3,
        metadata=source("modelling choice: +-0.05 mm, inside the kerf's +-0.13 mm spread between cuts"),
    )

    def __post_init__(self):
        require_in_range("petg_yield_strain", self.petg_yield_strain, 0.0, 0.2, low_inclusive=False)
        require_in_range("min_link_width_m", self.min_link_width_m, 0.0, 5e-3)
        require_in_range("cut_tolerance_m", self.cut_tolerance_m, 0.0, 1e-3)


@dataclass(frozen=True)
class RobotDesign:
    """Every physical parameter of the robot and its scenes (see the module docstring).

    Attributes:
        mechanism: The four links and the shuttle's bias.
        membrane: VHB 4910 and its pre-stretch.
        actuator: The membrane's in-plane geometry (frame, shuttle, electrode width; the
            I-DEA's shuttle offset at bonding).
        assembly: Bonded state and link model.
        pads: The electroadhesive pads: geometry, EA force law, engage and release lag.
        drive: The high-voltage converters (current limit, bleed) and the capacitances they charge.
        substrates: Friction coefficient and pad release time per substrate.
        bodies: Masses of the robot, its shuttle (the frame gets the rest).
        scene: Payload and gap height.
        limits: What a robot to be cut must stay within (yield strain, the cutter's narrowest
            link, its tolerance): the optimiser's constraints, no run's physics.
    """

    mechanism: MechanismParams = field(default_factory=lambda: MechanismParams(bias_m=4e-3))
    membrane: Elastomer = field(default_factory=Elastomer)
    actuator: DEAGeometry = field(default_factory=DEAGeometry)
    assembly: Assembly = field(default_factory=Assembly)
    pads: PadParams = field(default_factory=PadParams)
    drive: Drive = field(default_factory=Drive)
    substrates: Substrates = field(default_factory=Substrates)
    bodies: Bodies = field(default_factory=Bodies)
    scene: Scene = field(default_factory=Scene)
    limits: Limits = field(default_factory=Limits)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            if not isinstance(getattr(self, f.name), _group_types()[f.name]):
                raise ValueError(
                    f"{f.name}={getattr(self, f.name)!r} must be a {_group_types()[f.name].__name__}"
                )
        self.bodies.frame_mass_kg(self.pads.mass_kg)  # a frame with some mass left
        bow = self.mechanism.frame_inward_m
        if bow > 0.0 and (self.assembly.membrane_on_links or not self.assembly.axial_stretch):
            raise ValueError(
                f"mechanism.frame_inward_m={bow!r} m needs assembly.axial_stretch=True and "
                "assembly.membrane_on_links=False: a bowed frame's links are modelled with their "
                "axial stiffness and the membrane on the shuttle alone"
            )

    # --- the physics objects it makes -------------------------------------------------------

    def bidea(self, *, lookup_points: int = 100, lookup_interpolation: str = "cubic") -> BiDEA:
        """The Bi-DEA: this design's membrane on its mechanism, bonded as its assembly says."""
        return BiDEA(
            self.mechanism,
            self.membrane,
            self.actuator,
            bonded_state=self.assembly.bonded_state,
            axial_stretch=self.assembly.axial_stretch,
            membrane_on_links=self.assembly.membrane_on_links,
            lookup_points=lookup_points,
            lookup_interpolation=lookup_interpolation,
        )

    def pads_on(self, substrate: str) -> PadParams:
        """The pads holding on ``substrate`` ("paper", "acrylic"): ``pads`` with that
        substrate's release time where it has one (:meth:`Substrates.release_time_on`)."""
        return pad_on(self.pads, self.substrates.substrate(substrate))

    @property
    def max_sector_voltage_v(self) -> float:
        """The highest voltage (V) a DEA sector may be driven to: the drive's rated output or
        the membrane's breakdown at rest (breakdown field times pre-stretched thickness),
        whichever is lower. Stretched further in a run, a sector thins and may break down
        below it: the simulator stops there with an error."""
        breakdown = self.membrane.breakdown_field_v_per_m * self.membrane.prestretched_thickness_m
        return min(self.drive.max_output_voltage_v, breakdown)

    # --- names ------------------------------------------------------------------------------

    @classmethod
    def paths(cls) -> tuple[str, ...]:
        """Every leaf's dotted path, in the tree's order (``"mechanism.bias_m"``, ...)."""
        return tuple(_leaf_fields())

    @classmethod
    def resolve(cls, name: str) -> str:
        """The dotted path ``name`` stands for: itself, or the one leaf called so.

        Raises:
            ValueError: Naming the nearest path, if ``name`` is no path nor a unique leaf name.
        """
        paths = cls.paths()
        if name in paths:
            return name
        matches = [p for p in paths if p.rsplit(".", 1)[1] == name]
        if len(matches) == 1:
            return matches[0]
        if matches:
            raise ValueError(f"design field {name!r} is ambiguous: one of {matches}")
        error = unknown_name_error("design field", name, [*paths, *(p.rsplit(".", 1)[1] for p in paths)])
        raise ValueError(f"{error}; all: `bistable-robot design --show`")

    def get(self, name: str):
        """The value of the leaf ``name`` (a dotted path or a unique leaf name)."""
        value = self
        for part in self.resolve(name).split("."):
            value = getattr(value, part)
        return value

    def replace(self, changes: Mapping[str, object]) -> RobotDesign:
        """A copy with the leaves named in ``changes`` (dotted paths or unique leaf names) set;
        each changed group is rebuilt, so it is validated as on construction."""
        grouped: dict[str, dict[str, object]] = {}
        for name, value in changes.items():
            group, leaf = self.resolve(name).split(".")
            current = getattr(getattr(self, group), leaf)
            if type(value) is int and isinstance(current, float):
                value = float(value)  # 4 in a file or on a command line is the float 4.0
            elif isinstance(value, float) and value.is_integer() and type(current) is int:
                value = int(value)  # and 4.0 from a command line, for a count, is the integer 4
            elif isinstance(value, float) and type(value) is not float:
                value = float(value)  # a numpy float from a fit: a plain float (its TOML, digest)
            grouped.setdefault(group, {})[leaf] = value
        return dataclasses.replace(
            self, **{g: dataclasses.replace(getattr(self, g), **leaves) for g, leaves in grouped.items()}
        )

    def changes_from(self, other: RobotDesign) -> dict[str, object]:
        """``{path: value}`` of the leaves where this design differs from ``other``."""
        theirs = dict(_leaves(other))
        return {p: v for p, v in _leaves(self) if not _same(v, theirs[p])}

    # --- files ------------------------------------------------------------------------------

    def to_dict(self) -> dict[str, dict[str, object]]:
        """``{group: {leaf: value}}``."""
        out: dict[str, dict[str, object]] = {}
        for path, value in _leaves(self):
            group, leaf = path.split(".")
            out.setdefault(group, {})[leaf] = value
        return out

    def to_toml(self) -> str:
        """The whole design as TOML, one table per group, floats by ``repr`` (exact round trip)."""
        lines = ["# bistable_robot design: every physical parameter, SI units (see docs/design.md)"]
        for group, leaves in self.to_dict().items():
            lines += ["", f"[{group}]"]
            lines += [f"{leaf} = {_toml_value(value)}" for leaf, value in leaves.items()]
        return "\n".join(lines) + "\n"

    @classmethod
    def from_dict(cls, tables: Mapping[str, Mapping[str, object]], *, base: RobotDesign | None = None):
        """A design from ``{group: {leaf: value}}``, starting from ``base`` (default priors)."""
        changes = {}
        for group, leaves in tables.items():
            if not isinstance(leaves, Mapping):
                raise ValueError(f"design table [{group}] must hold key = value lines, got {leaves!r}")
            for leaf, value in leaves.items():
                path = f"{group}.{leaf}"
                if path not in cls.paths():
                    cls.resolve(path)  # raises, naming the nearest field
                changes[path] = value
        return (base or cls()).replace(changes)

    @property
    def digest(self) -> str:
        """sha256 of the design's TOML: the design's identity in result keys."""
        return hashlib.sha256(self.to_toml().encode()).hexdigest()


@functools.cache
def _group_types() -> dict[str, type]:
    """``{group: its class}``, from RobotDesign's annotations."""
    return typing.get_type_hints(RobotDesign)


def _leaves(design: RobotDesign) -> Iterator[tuple[str, object]]:
    for group in dataclasses.fields(design):
        value = getattr(design, group.name)
        for leaf in dataclasses.fields(value):
            yield f"{group.name}.{leaf.name}", getattr(value, leaf.name)


@functools.cache
def _leaf_fields() -> dict[str, dataclasses.Field]:
    """``{path: its dataclass field}`` of every leaf, in the tree's order, from the classes alone
    (made once: names are resolved on every override)."""
    return {
        f"{group.name}.{leaf.name}": leaf
        for group in dataclasses.fields(RobotDesign)
        for leaf in dataclasses.fields(_group_types()[group.name])
    }


def field_sources() -> dict[str, str]:
    """``{path: source}`` of every leaf, from the fields' ``source`` metadata ("" if none)."""
    return {path: leaf.metadata.get("source", "") for path, leaf in _leaf_fields().items()}


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(float(value))  # shortest repr: read back exactly (numpy's repr names its type)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise ValueError(f"design value {value!r} cannot be written to TOML")


def load_design(path, *, base: RobotDesign | None = None) -> RobotDesign:
    """Read a design TOML file; fields it leaves out keep ``base``'s values (default
    :func:`calibrated_design`).

    Raises:
        ValueError: Naming the file, if it is missing, not TOML, or has an unknown field or a
            value out of range.
    """
    path = Path(path)
    try:
        tables = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"--design {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"--design {str(path)!r} is not a TOML design file: {error}") from None
    mechanism = tables.get("mechanism", {})
    # Files written before the drawn width held the effective width there: say how it is read.
    drawn_alone = (
        isinstance(mechanism, Mapping) and "link_width_m" in mechanism and "kerf_loss_m" not in mechanism
    )
    try:
        design = RobotDesign.from_dict(tables, base=calibrated_design() if base is None else base)
    except ValueError as error:
        old = " (a file that gave the effective width needs kerf_loss_m = 0)" if drawn_alone else ""
        raise ValueError(f"--design {str(path)!r}: {error}{old}") from None
    if drawn_alone:
        warnings.warn(
            f"--design {str(path)!r} sets mechanism.link_width_m but not mechanism.kerf_loss_m: it is "
            f"read as the drawn width, the links bending with it less the base's "
            f"{design.mechanism.kerf_loss_m:g} m; a file that gave the effective width needs kerf_loss_m = 0",
            stacklevel=2,
        )
    return design


def calibrated_design() -> RobotDesign:
    """The package's default robot: the prior design with the stored calibration applied
    (:func:`bistable_robot.model.calibration_record.calibrated_changes`)."""
    from bistable_robot.model.calibration_record import calibrated_changes

    return _calibrated(tuple(sorted(calibrated_changes().items())))


@functools.lru_cache(maxsize=4)
def _calibrated(changes: tuple) -> RobotDesign:
    return RobotDesign().replace(dict(changes))
