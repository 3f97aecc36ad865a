"""The laser-cutter file of a design: the PETG mechanism's outline in mm, as DXF or SVG (no MuJoCo).

What is cut. Frame, links and shuttle are one part, cut from one PETG sheet: the four links join the
shuttle to the frame's side rails, so a link or the shuttle cut on its own contour would fall out of
the sheet. The part is therefore drawn as a laser cutter's operator expects a part with holes, every
contour a closed polyline on layer ``CUT`` (DXF) / in the group ``id="CUT"`` (SVG):

- ``outline`` (1 contour, counter-clockwise): the frame's outer square, of side
  ``actuator.frame_length_m + 2 rail_width_m``;
- ``windows`` (4 contours, clockwise): the holes inside it, which the membrane spans later. On each
  side of the shuttle along x a sector window (frame, the two outer links, the shuttle's edge;
  Sector I on +x, II on -x, :mod:`bistable_robot.physics.dea`), and on each side along y the strip
  between that side's two links (:mod:`bistable_robot.physics.bidea`: "a strip of membrane between
  them").

The sheet left between the holes is the part: the rails, the four links, the shuttle. ``pads``
(3 contours) are the pads' places, circles of ``pads.diameter_m`` where the model builder puts them
(:mod:`bistable_robot.sim.model_builder`: front and rear on the frame's edges ``x = +-F/2``, the
middle one under the shuttle's centre), on layer ``PADS`` / group ``id="PADS"``: a reference for gluing
(engrave it or switch it off), never a cut; the pads are polyimide, not PETG, and overhang the frame.
A circle is a polygon of :data:`PAD_POINTS` corners (3.8 um off the 25 mm circle).

Geometry (mm; the frame body's axes of ``models/robot_core.xml`` seen from above: x the crawl axis
toward the front pad, y across it, origin at the frame's centre). The frame's inner square has side
``F = actuator.frame_length_m``, the shuttle is a square of side ``s = actuator.shuttle_length_m``.
The sheet is cut in the stable state a1 (``d = 0``, :mod:`bistable_robot.physics.mechanism`): the
shuttle's centre sits ``h = mechanism.bias_m`` off the frame's centre along the motion axis, at
``x = -direction h`` (``+h`` bonded at a5, where +x is -d:
:attr:`~bistable_robot.physics.bidea.BiDEA.direction`).
Each link is a straight strip of the DRAWN width ``mechanism.link_width_m``, square to its axis
(not the effective width: the laser's kerf takes ``kerf_loss_m`` off it; no kerf offset is drawn,
that is the operator's setting). It runs from the shuttle's edge ``y = +-s/2`` to the side rail's inner
edge ``y = +-F/2``, leaning ``mechanism.as_cut_angle_rad`` off y, so its edges are
``mechanism.link_length_m`` long and its frame end sits ``h`` along x from its shuttle end, at the
rail's middle (``x = +-s/2``), where the chord is square to the motion axis at ``d = h``. Two links per
side, their outer edges through the shuttle's corners: the centreline sits ``w / (2 cos theta0)`` in
from the shuttle's edge (:mod:`bistable_robot.show.drawing` draws it ``w/2`` in; the cut meets the
corner without a 5 um jog). Corners are sharp: the model clamps the links at the shuttle and the rail.

A link drawn narrower than the cutter makes (``limits.min_link_width_m``) is refused.

Rails. The design holds no rail width: :data:`RAIL_WIDTH_M` unless ``rail_width_m`` is given, checked
as :class:`~bistable_robot.physics.frame.FrameParams` checks it. A design whose links do not reach the
rails (``mechanism.link_span_m`` other than ``(F - s)/2``) cannot be cut and is refused.

Files. DXF R2010: ``$INSUNITS`` = 4 (mm), ``$MEASUREMENT`` = 1, ``LWPOLYLINE`` closed, no TEXT (a cutter
would cut it); the design's digest in the header's custom property :data:`DIGEST_PROPERTY`
(``doc.header.custom_vars``). SVG: width, height and viewBox in mm, y up as in the DXF (the file's y is
flipped), one closed ``<path>`` per contour; the digest in an XML comment and in ``<desc>``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from bistable_robot.model.design import RobotDesign
from bistable_robot.physics.frame import FrameParams
from bistable_robot.util.atomic import atomic_write, check_writable

RAIL_WIDTH_M = 3e-3
"""The frame rails' in-plane width (m) when none is given: the paper gives none; 3 mm is the worked
case of ``docs/frame_compliance.md`` (assumed 2-5 mm; 5.27 mm would be all of the 1.8 g robot)."""
PAD_POINTS = 128
"""Corners of a pad's circle: 12.5 mm r (1 - cos(pi/128)) = 3.8 um from the true circle."""
LAYERS = {"outline": "CUT", "windows": "CUT", "pads": "PADS"}
"""The layer (DXF) or group id (SVG) of each kind of contour of :func:`cut_contours`."""
COLOURS = {"CUT": (1, "#ff0000"), "PADS": (5, "#0000ff")}
"""Per layer, the DXF colour index and the SVG stroke: red cuts, blue marks (the cutters' usual)."""
SUFFIXES = (".dxf", ".svg")
DIGEST_PROPERTY = "BISTABLE_ROBOT_DESIGN_SHA256"
"""The DXF header's custom property holding ``design.digest``."""
SVG_MARGIN_MM = 1.0
"""Blank border of the SVG page around the drawing (mm)."""
SPAN_TOLERANCE_M = 1e-9
"""How far (m) the links' span may miss the gap between shuttle and rails (float rounding)."""


def _dimensions(design: RobotDesign, rail_width_m: float) -> dict[str, float]:
    """The lengths the cut is made of, in mm, after checking that the part can be cut."""
    mech, act = design.mechanism, design.actuator
    FrameParams(rail_width_m=rail_width_m, inner_length_m=act.frame_length_m)  # checks the width
    gap = 0.5 * (act.frame_length_m - act.shuttle_length_m)
    if not math.isclose(mech.link_span_m, gap, rel_tol=0.0, abs_tol=SPAN_TOLERANCE_M):
        raise ValueError(
            f"mechanism.link_span_m={mech.link_span_m!r} m does not reach the rails: a cut needs it "
            f"equal to (actuator.frame_length_m - actuator.shuttle_length_m)/2 = {gap!r} m; set them together"
        )
    narrowest = design.limits.min_link_width_m
    if mech.link_width_m < narrowest:
        raise ValueError(
            f"mechanism.link_width_m={mech.link_width_m!r} m is below the cutter's narrowest link, "
            f"limits.min_link_width_m={narrowest!r} m: draw it wider, or set that limit for a finer cutter"
        )
    theta0 = mech.as_cut_angle_rad
    half_width = 0.5 * mech.link_width_m / math.cos(theta0)  # along x, across the leaning strip
    if 4.0 * half_width >= act.shuttle_length_m:
        raise ValueError(
            f"mechanism.link_width_m={mech.link_width_m!r} m: two links leaning {math.degrees(theta0):.1f} "
            f"deg overlap on the actuator.shuttle_length_m={act.shuttle_length_m!r} m shuttle; allowed: "
            f"link_width_m < {0.5 * act.shuttle_length_m * math.cos(theta0):g} m"
        )
    direction = design.bidea().direction
    return {
        "a": 500.0 * act.shuttle_length_m,  # the shuttle's half side, mm
        "b": 500.0 * act.frame_length_m,  # the frame's inner half side, mm
        "rail": 1e3 * rail_width_m,
        "xc": -direction * 1e3 * mech.bias_m,  # the shuttle's centre as cut
        "shift": direction * 1e3 * mech.bias_m,  # a link's frame end less its shuttle end, along x
        "hw": 1e3 * half_width,
        "pad_r": 500.0 * design.pads.diameter_m,
    }


def cut_contours(design: RobotDesign, *, rail_width_m: float = RAIL_WIDTH_M) -> dict[str, list[np.ndarray]]:
    """The closed contours of ``design``'s laser cut, in mm (layout: the module docstring).

    Args:
        design: The robot; its mechanism, actuator and pads give every length but the rails'.
        rail_width_m: In-plane width of the frame's rails, m.

    Returns:
        ``{"outline": [1], "windows": [4], "pads": [3]}``, each contour an array (n, 2) of
        ``(x, y)`` mm, its last corner joined back to its first (not repeated). Layers: :data:`LAYERS`.

    Raises:
        ValueError: The rail width is out of range, the links miss the rails or overlap.
    """
    g = _dimensions(design, rail_width_m)
    a, b, xc, shift, hw = g["a"], g["b"], g["xc"], g["shift"], g["hw"]

    def edge(link: int, side: int) -> tuple[float, float]:
        """x of one link edge at the shuttle (y = a) and at the rail (y = b); link, side: -1 or +1."""
        at_shuttle = xc + link * (a - hw) + side * hw
        return at_shuttle, at_shuttle + shift

    strip = np.array([(edge(-1, 1)[0], a), (edge(-1, 1)[1], b), (edge(1, -1)[1], b), (edge(1, -1)[0], a)])
    sectors = []
    for k in (1, -1):  # +x (Sector I), -x (Sector II); each traced clockwise
        top = edge(k, k)[1]
        ring = [(top, b), (k * b, b), (k * b, -b), (top, -b), (xc + k * a, -a), (xc + k * a, a)]
        sectors.append(np.array(ring if k == 1 else ring[::-1]))
    mirror = np.array([1.0, -1.0])
    # Mirrored in y and reversed, the -y strip keeps the clockwise turn of the +y one.
    windows = [sectors[0], strip, sectors[1], (strip * mirror)[::-1]]
    c = b + g["rail"]
    outline = np.array([(-c, -c), (c, -c), (c, c), (-c, c)])
    turn = np.linspace(0.0, 2.0 * math.pi, PAD_POINTS, endpoint=False)
    circle = g["pad_r"] * np.column_stack([np.cos(turn), np.sin(turn)])
    pads = [circle + np.array([x, 0.0]) for x in (b, xc, -b)]  # front, middle (under the shuttle), rear
    return {"outline": [outline], "windows": windows, "pads": pads}


def check_cut_path(path, what: str = "--cut") -> str:
    """The format (``"dxf"`` or ``"svg"``) of ``path`` by its suffix, after checking it can be written.

    Raises:
        ValueError: One line naming ``what``, the path and what is allowed (:data:`SUFFIXES`), or why
            its folder cannot be written (:func:`~bistable_robot.util.atomic.check_writable`).
    """
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        got = f"the suffix {suffix!r}" if suffix else "no suffix"
        raise ValueError(f"{what} {str(path)!r} has {got}; allowed: {', '.join(SUFFIXES)}")
    check_writable(path, what)
    return suffix[1:]


def write_cut(
    design: RobotDesign, path, *, rail_width_m: float = RAIL_WIDTH_M, what: str = "--cut"
) -> dict[str, int]:
    """Write ``design``'s laser cut to ``path``, DXF or SVG by its suffix, atomically (mm).

    Args:
        design: The robot (:func:`cut_contours`).
        path: A ``.dxf`` or ``.svg`` file.
        rail_width_m: In-plane width of the frame's rails, m.
        what: How the user gave the path, for the messages.

    Returns:
        ``{layer: closed contours written on it}``, e.g. ``{"CUT": 5, "PADS": 3}``.

    Raises:
        ValueError: A suffix other than :data:`SUFFIXES`, a folder that cannot be written, or a
            design that cannot be cut (:func:`cut_contours`); OSError if the write fails.
    """
    kind = check_cut_path(path, what)
    contours = cut_contours(design, rail_width_m=rail_width_m)
    if kind == "dxf":
        doc = _dxf(contours, design, rail_width_m)
        atomic_write(path, doc.saveas, suffix=".dxf")
    else:
        atomic_write(path, _svg(contours, design, rail_width_m))
    counts: dict[str, int] = {}
    for group, rings in contours.items():
        counts[LAYERS[group]] = counts.get(LAYERS[group], 0) + len(rings)
    return counts


def _dxf(contours: dict[str, list[np.ndarray]], design: RobotDesign, rail_width_m: float):
    """The DXF document (ezdxf) of ``contours`` (mm), the digest in its header's custom properties."""
    import ezdxf  # here: the CLI's other commands never pay for its import
    from ezdxf import units

    doc = ezdxf.new("R2010", setup=False)
    doc.units = units.MM  # $INSUNITS = 4: a cutter reads the numbers as mm
    doc.header["$MEASUREMENT"] = 1  # metric
    doc.header.custom_vars.append(DIGEST_PROPERTY, design.digest)
    doc.header.custom_vars.append("BISTABLE_ROBOT_RAIL_WIDTH_MM", repr(1e3 * rail_width_m))
    doc.header.custom_vars.append("BISTABLE_ROBOT_LAYERS", "CUT: cut (outline, windows); PADS: reference")
    for layer, (colour, _) in COLOURS.items():
        doc.layers.add(layer, color=colour)
    msp = doc.modelspace()
    for group, rings in contours.items():
        for ring in rings:
            msp.add_lwpolyline(ring.tolist(), format="xy", close=True, dxfattribs={"layer": LAYERS[group]})
    # $EXTMIN/$EXTMAX, which ezdxf copies from the model space's on saving and leaves unset:
    # viewers and cutters zoom to the drawing.
    corners = np.concatenate([ring for rings in contours.values() for ring in rings])
    low, high = corners.min(axis=0), corners.max(axis=0)
    msp.dxf.extmin, msp.dxf.extmax = (*low, 0.0), (*high, 0.0)
    doc.set_modelspace_vport(height=float(high[1] - low[1]) * 1.1, center=tuple((low + high) / 2))
    return doc


def _svg(contours: dict[str, list[np.ndarray]], design: RobotDesign, rail_width_m: float) -> str:
    """The SVG text of ``contours`` (mm): one group per layer, one closed path per contour."""
    corners = np.concatenate([ring for rings in contours.values() for ring in rings])
    low, high = corners.min(axis=0) - SVG_MARGIN_MM, corners.max(axis=0) + SVG_MARGIN_MM
    width, height = high - low
    root = ET.Element(
        "svg",
        xmlns="http://www.w3.org/2000/svg",
        version="1.1",
        width=f"{width:.6f}mm",
        height=f"{height:.6f}mm",
        # The page's y runs down: the paths are drawn at -y, so the picture is the DXF's, y up.
        viewBox=f"{low[0]:.6f} {-high[1]:.6f} {width:.6f} {height:.6f}",
    )
    ET.SubElement(root, "title").text = "bistable_robot laser cut (mm)"
    ET.SubElement(root, "desc").text = (
        f"design sha256 {design.digest}; rails {1e3 * rail_width_m:g} mm; "
        "group CUT: cut (outline, windows); group PADS: pads' places, reference, not a cut"
    )
    groups = {}
    for layer, (_, stroke) in COLOURS.items():
        groups[layer] = ET.SubElement(
            root, "g", id=layer, fill="none", stroke=stroke, attrib={"stroke-width": "0.1"}
        )
    for group, rings in contours.items():
        for ring in rings:
            # Rounded to 1 nm first, so that no -0.000000 is printed (+ 0.0 turns -0.0 into 0.0).
            page = np.round(ring * (1.0, -1.0), 6) + 0.0
            points = " L ".join(f"{x:.6f},{y:.6f}" for x, y in page)
            ET.SubElement(groups[LAYERS[group]], "path", d=f"M {points} Z")
    comment = f"<!-- bistable_robot laser cut, mm; design sha256 {design.digest} -->"
    return f'<?xml version="1.0" encoding="UTF-8"?>\n{comment}\n{ET.tostring(root, encoding="unicode")}\n'
