"""The design tree as a table: ``docs/design.md``'s field table and ``docs/design.toml``.

Usage: .venv/bin/python scripts/design_table.py

Reads the library only: the fields and their order from :class:`bistable_robot.model.design.RobotDesign`,
the priors from ``RobotDesign()``, the package's default robot from ``calibrated_design()``,
each default's source from the fields' ``source`` metadata, and, for a fitted field, the datum it
was fitted to from the stored calibration report (``bistable_robot/data/calibration.json``).
Writes the table between the markers of ``docs/design.md`` and the default design as TOML.
"""

from pathlib import Path

from bistable_robot.model.calibration_record import load
from bistable_robot.model.design import RobotDesign, calibrated_design, field_sources
from bistable_robot.util.atomic import atomic_write

DOCS = Path(__file__).resolve().parents[1] / "docs"
BEGIN, END = "<!-- design table: scripts/design_table.py -->", "<!-- end of design table -->"
UNITS = {
    "_m": "m",
    "_pa": "Pa",
    "_v": "V",
    "_s": "s",
    "_kg": "kg",
    "_n": "N",
    "_v_per_m": "V/m",
    "_pa_s": "Pa s",
}


def unit(path: str) -> str:
    """The SI unit a field's name ends in ("-" for a number without one)."""
    for suffix in sorted(UNITS, key=len, reverse=True):
        if path.endswith(suffix):
            return UNITS[suffix]
    return "-"


def cell(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else f"`{value}`"


def table() -> str:
    prior, default = RobotDesign(), calibrated_design()
    sources = field_sources()
    fitted = {f["path"]: f for f in load()["report"]["fitted"]}
    lines = [
        "| field | unit | default | prior | source |",
        "|---|---|---|---|---|",
    ]
    for path in RobotDesign.paths():
        source = sources[path]
        if path in fitted:
            source = f"**calibrated** ({fitted[path]['test']}): {fitted[path]['note']}; prior: {source}"
        lines.append(
            f"| `{path}` | {unit(path)} | {cell(default.get(path))} | {cell(prior.get(path))} | {source} |"
        )
    return "\n".join(lines)


def main() -> None:
    page = DOCS / "design.md"
    text = page.read_text()
    head, _, rest = text.partition(BEGIN)
    _, _, tail = rest.partition(END)
    atomic_write(page, f"{head}{BEGIN}\n{table()}\n{END}{tail}")
    atomic_write(DOCS / "design.toml", calibrated_design().to_toml())
    print(f"wrote {page} and {DOCS / 'design.toml'}")


if __name__ == "__main__":
    main()
