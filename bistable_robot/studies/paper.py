"""Every number of the paper the package uses, in one table, each with its source text.

Each number names the figure or section it comes from (docs/sources.md, The paper). Two kinds live
here:

* the six **calibration data** (:data:`CALIBRATION_KEYS`): a parameter is fitted to each of
  them (:mod:`bistable_robot.studies.calibration` builds its ``DATA`` from them,
  :mod:`bistable_robot.studies.bench` its ``PAPER_BENCH``), so the model meeting them is no evidence;
* the **predictions** the validation table compares against (:mod:`bistable_robot.studies.validation`),
  and the test conditions the data were measured at (4 kV, 2.5 kV, the 3.5 kV crossover).

Each :class:`PaperNumber` keeps the number as printed (``number``, ``unit``) and in SI
(:attr:`PaperNumber.si`); ``quote`` is the paper's own sentence, so that a reader can find it
in the text. Nothing here is computed or tuned.
"""

from __future__ import annotations

from dataclasses import dataclass

_TO_SI = {"mm": ("m", 1e-3), "mN": ("N", 1e-3), "mm/s": ("m/s", 1e-3), "kV": ("V", 1e3)}
"""Printed unit -> (SI unit, factor)."""


@dataclass(frozen=True)
class PaperNumber:
    """One number printed in the paper.

    Attributes:
        key: Identifier (``"idea_stroke_4kv"``).
        number: The value as printed, in ``unit``.
        unit: The printed unit (``"mm"``, ``"mN"``, ``"mm/s"``, ``"kV"``).
        source: Where it is (figure, section) and what it measures, in one line.
        quote: The paper's sentence that states it.
    """

    key: str
    number: float
    unit: str
    source: str
    quote: str

    def __post_init__(self):
        if self.unit not in _TO_SI:
            raise ValueError(f"unit={self.unit!r} is unknown; allowed: {sorted(_TO_SI)}")

    @property
    def si(self) -> float:
        """The value in SI units (:attr:`si_unit`)."""
        return self.number * _TO_SI[self.unit][1]

    @property
    def si_unit(self) -> str:
        """The SI unit of :attr:`si` (``"m"``, ``"N"``, ``"m/s"``, ``"V"``)."""
        return _TO_SI[self.unit][0]

    def in_unit(self, unit: str) -> float:
        """The value in ``unit``: the printed number itself in the printed unit, or in another of
        the same SI unit (``"mm"``, ``"m"``)."""
        if unit == self.unit:
            return self.number
        if unit == self.si_unit:
            return self.si
        if unit not in _TO_SI or _TO_SI[unit][0] != self.si_unit:
            raise ValueError(f"unit={unit!r} cannot express {self.key} ({self.unit})")
        return self.si / _TO_SI[unit][1]


_FIG6A = (
    "At 4kv, the displacement of Bi-DEA has dramatically increased to 4.35mm ($h$=4mm) and 6.71mm "
    "($h$=4.5mm) from 2.89mm (I-DEA), which is an improvement of 151% and 232%, respectively."
)
_FIG6C = "The maximum force of Bi-DEA ($h$=4mm) is 400mN, while the Bi-DEA ($h$=4.5mm) is 630mN."
_FIG8 = "The maximum tangential force is 490mN on the acrylic surface and 549mN on the paper."

NUMBERS: dict[str, PaperNumber] = {
    n.key: n
    for n in (
        # --- the calibration data -------------------------------------------------------
        PaperNumber(
            "idea_max_force_4kv",
            180.0,
            "mN",
            "paper, Conclusion: I-DEA maximum output force 180 mN (4 kV, Fig. 6c)",
            "the maximum output force rises from 180mN to 630mN.",
        ),
        PaperNumber(
            "idea_stroke_4kv", 2.89, "mm", "paper, Fig. 6a / Sec. III-B: I-DEA 2.89 mm at a 4 kV step", _FIG6A
        ),
        PaperNumber(
            "ea_force_acrylic_2.5kv",
            490.0,
            "mN",
            "paper, Fig. 8: EA-pad tangential force on acrylic, 2.5 kV",
            _FIG8,
        ),
        PaperNumber(
            "ea_force_paper_2.5kv",
            549.0,
            "mN",
            "paper, Fig. 8: EA-pad tangential force on paper, 2.5 kV",
            _FIG8,
        ),
        PaperNumber(
            "bidea_stroke_4kv_h4",
            4.35,
            "mm",
            "paper, Fig. 6a / Sec. III-B: Bi-DEA (h = 4 mm) 4.35 mm at 4 kV",
            _FIG6A,
        ),
        # --- predictions the validation table compares against ------------------------------
        PaperNumber(
            "bidea_stroke_4kv_h4.5",
            6.71,
            "mm",
            "paper, Fig. 6a / Sec. III-B: Bi-DEA (h = 4.5 mm) 6.71 mm at 4 kV",
            _FIG6A,
        ),
        PaperNumber(
            "bidea_max_force_h4",
            400.0,
            "mN",
            "paper, Fig. 6c / Sec. III-B: Bi-DEA (h = 4 mm) maximum output force 400 mN at 4 kV",
            _FIG6C,
        ),
        PaperNumber(
            "bidea_max_force_h4.5",
            630.0,
            "mN",
            "paper, Fig. 6c / Sec. III-B: Bi-DEA (h = 4.5 mm) maximum output force 630 mN at 4 kV",
            _FIG6C,
        ),
        PaperNumber(
            "speed_horizontal_paper_1hz",
            3.33,
            "mm/s",
            "paper, Fig. 10a / 11, Sec. IV: horizontal crawling on paper, 3.33 mm/s at 1 Hz",
            "In this scenario, the robot achieved a maximum speed of 3.33 mm/s (0.07 body length per "
            "second and 2.78 body thickness per second) at a frequency of 1 Hz.",
        ),
        PaperNumber(
            "speed_vertical_acrylic_max",
            2.38,
            "mm/s",
            "paper, Fig. 10c / 11, Sec. IV-C: largest vertical climbing speed on acrylic, 2.38 mm/s",
            "the robot achieved a maximum vertical climbing speed of 2.38 mm/s on an acrylic substrate "
            "(Fig. 11).",
        ),
        # --- test conditions --------------------------------------------------------------------
        PaperNumber(
            "actuator_voltage",
            4.0,
            "kV",
            "paper, Fig. 6: the actuators' step voltage (Fig. 6a's 4 kV point, Fig. 6b, 6c)",
            _FIG6A,
        ),
        PaperNumber(
            "pad_voltage",
            2.5,
            "kV",
            "paper, Fig. 8: the EA-pad's highest test voltage",
            "It can be seen the force increased with the voltage from 0 to 2.5kV.",
        ),
        PaperNumber(
            "idea_ahead_below",
            3.5,
            "kV",
            "paper, Fig. 6a / Sec. III-B: the I-DEA's stroke exceeds the Bi-DEAs' below 3.5 kV",
            "The I-DEA has a larger displacement than the Bi-DEAs when the voltage is less than 3.5kv.",
        ),
    )
}

CALIBRATION_KEYS = (
    "idea_max_force_4kv",
    "idea_stroke_4kv",
    "ea_force_acrylic_2.5kv",
    "ea_force_paper_2.5kv",
    "bidea_stroke_4kv_h4",
    "speed_horizontal_paper_1hz",
)
"""The numbers parameters are fitted to (docs/sources.md, The paper); every other one is a prediction
or a test condition."""


def number(key: str) -> PaperNumber:
    """The paper's number called ``key``; a ValueError lists the known keys."""
    try:
        return NUMBERS[key]
    except KeyError:
        raise ValueError(f"paper number {key!r} is unknown; allowed: {sorted(NUMBERS)}") from None
