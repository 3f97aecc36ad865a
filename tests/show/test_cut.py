"""The laser-cutter file (bistable_robot.show.cut): read back with ezdxf and xml.etree, the links'
drawn width and as-cut length come out of the geometry itself, every contour is closed, and the
design's digest is in the header; the CLI writes it and refuses a bad suffix in one line."""

import math
import re
import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import pytest

from bistable_robot.cli import main
from bistable_robot.model.design import calibrated_design
from bistable_robot.show.cut import DIGEST_PROPERTY, cut_contours, write_cut

UM_IN_MM = 1e-3
SVG = "{http://www.w3.org/2000/svg}"

DESIGNS = {
    "calibrated": lambda: calibrated_design(),
    "changed": lambda: calibrated_design().replace(
        {"mechanism.link_width_m": 0.45e-3, "mechanism.bias_m": 4.5e-3}
    ),
}


def _rings(doc) -> dict[str, list[np.ndarray]]:
    """``{layer: [corners (n, 2) mm]}`` of the closed LWPOLYLINEs of a DXF read back."""
    rings: dict[str, list[np.ndarray]] = {}
    for entity in doc.modelspace():
        assert entity.dxftype() == "LWPOLYLINE", entity.dxftype()  # no TEXT, nothing else
        assert entity.closed
        rings.setdefault(entity.dxf.layer, []).append(np.array(entity.get_points("xy")))
    return rings


def _links_from_edges(rings: list[np.ndarray]) -> tuple[list[float], list[float], list[float]]:
    """The links as the cut's slanted edges give them: each edge's length and lean off y, and
    each edge's distance to the nearest parallel slanted edge (the link's other side), mm, rad."""
    edges = []
    for ring in rings:
        for start, end in zip(ring, np.roll(ring, -1, axis=0), strict=True):
            step = end - start
            if min(abs(step[0]), abs(step[1])) > 1e-9:  # neither along x nor along y: a link edge
                edges.append((start, end))
    lengths = [float(np.hypot(*(end - start))) for start, end in edges]
    leans = [math.atan2(abs(end[0] - start[0]), abs(end[1] - start[1])) for start, end in edges]
    widths = []
    for i, (start, end) in enumerate(edges):
        unit = (end - start) / np.hypot(*(end - start))
        middle = 0.5 * (start + end)
        others = [0.5 * (s + e) for j, (s, e) in enumerate(edges) if j != i]
        nearest = min(others, key=lambda m: float(np.hypot(*(m - middle))))
        offset = nearest - start
        widths.append(abs(float(offset[0] * unit[1] - offset[1] * unit[0])))
    return lengths, leans, widths


@pytest.mark.parametrize("name", DESIGNS)
def test_dxf_gives_back_the_drawn_link_width_and_length(name, tmp_path):
    design = DESIGNS[name]()
    mech = design.mechanism
    path = tmp_path / "robot.dxf"
    assert write_cut(design, path) == {"CUT": 5, "PADS": 3}
    doc = ezdxf.readfile(path)
    assert doc.header["$INSUNITS"] == 4  # mm
    assert doc.header.custom_vars.get(DIGEST_PROPERTY) == design.digest
    rings = _rings(doc)
    assert sorted(rings) == ["CUT", "PADS"] and len(rings["CUT"]) == 5 and len(rings["PADS"]) == 3
    lengths, leans, widths = _links_from_edges(rings["CUT"])
    assert len(lengths) == 8  # four links, two edges each
    assert np.allclose(lengths, 1e3 * mech.link_length_m, rtol=0.0, atol=UM_IN_MM)
    assert np.allclose(widths, 1e3 * mech.link_width_m, rtol=0.0, atol=UM_IN_MM)  # drawn, not effective
    assert np.allclose(leans, mech.as_cut_angle_rad, rtol=0.0, atol=1e-9)
    if mech.kerf_loss_m > 0.0:
        assert not np.allclose(widths, 1e3 * mech.effective_link_width_m, atol=UM_IN_MM)


def test_the_part_is_an_outline_around_four_windows():
    design = calibrated_design()
    contours = cut_contours(design)
    assert [len(contours[k]) for k in ("outline", "windows", "pads")] == [1, 4, 3]

    def area(ring):
        x, y = ring[:, 0], ring[:, 1]
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    [outline] = contours["outline"]
    side = 1e3 * design.actuator.frame_length_m
    assert area(outline) > 0.0 and all(area(w) < 0.0 for w in contours["windows"])  # outline CCW, holes CW
    inside = np.concatenate(contours["windows"])
    assert np.all(np.abs(inside) <= side / 2 + 1e-9)  # the holes stay within the rails
    # What the holes leave inside the frame is the shuttle and four links of the drawn width.
    mech, shuttle = design.mechanism, 1e3 * design.actuator.shuttle_length_m
    links = 4 * (1e3 * mech.link_width_m) * (1e3 * mech.link_length_m)
    assert side**2 + sum(area(w) for w in contours["windows"]) == pytest.approx(shuttle**2 + links, rel=1e-12)
    # Pads: front and rear on the frame's edges, the middle one under the shuttle as cut.
    centres = [ring.mean(axis=0) for ring in contours["pads"]]
    assert np.allclose(centres, [(side / 2, 0), (1e3 * mech.bias_m, 0), (-side / 2, 0)], atol=1e-9)
    radius = 500.0 * design.pads.diameter_m
    assert all(
        np.allclose(np.hypot(*(r - c).T), radius) for r, c in zip(contours["pads"], centres, strict=True)
    )


def test_svg_parses_with_the_same_closed_contours_and_the_digest(tmp_path):
    design = DESIGNS["changed"]()
    path = tmp_path / "robot.svg"
    write_cut(design, path)
    text = path.read_text()
    assert re.search(rf"<!--[^>]*{design.digest}[^>]*-->", text)  # the XML comment
    root = ET.parse(path).getroot()
    assert root.tag == f"{SVG}svg" and root.get("width").endswith("mm")
    assert design.digest in root.find(f"{SVG}desc").text
    groups = {g.get("id"): g.findall(f"{SVG}path") for g in root.findall(f"{SVG}g")}
    assert {k: len(v) for k, v in groups.items()} == {"CUT": 5, "PADS": 3}
    for paths in groups.values():
        assert all(re.fullmatch(r"M [-\d., L]+ Z", p.get("d")) for p in paths)
    # The SVG's corners are the DXF's, y flipped on the page.
    first = groups["CUT"][1].get("d")[2:-2].split(" L ")
    corners = np.array([[float(v) for v in c.split(",")] for c in first]) * (1.0, -1.0)
    assert np.allclose(corners, cut_contours(design)["windows"][0], atol=1e-6)


def test_the_design_command_writes_the_cut(tmp_path, capsys):
    path = tmp_path / "robot.dxf"
    assert main(["design", "--cut", str(path), "--set", "link_width_m=0.5mm"]) == 0
    out = capsys.readouterr().out.strip()
    assert "\n" not in out and out.startswith(f"wrote {path}")  # one line, not the TOML
    doc = ezdxf.readfile(path)
    design = calibrated_design().replace({"mechanism.link_width_m": 0.5e-3})
    assert doc.header.custom_vars.get(DIGEST_PROPERTY) == design.digest
    _, _, widths = _links_from_edges(_rings(doc)["CUT"])
    assert np.allclose(widths, 0.5, atol=UM_IN_MM)


@pytest.mark.parametrize("name", ["robot.pdf", "robot"])
def test_the_design_command_refuses_a_bad_suffix_in_one_line(name, tmp_path, capsys):
    path = tmp_path / name
    assert main(["design", "--cut", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert "--cut" in err and str(path) in err and ".dxf, .svg" in err
    assert list(tmp_path.iterdir()) == []


def test_a_design_whose_links_miss_the_rails_is_not_cut(tmp_path):
    design = calibrated_design().replace({"mechanism.link_span_m": 20e-3})
    with pytest.raises(ValueError, match=r"mechanism\.link_span_m=0\.02 m does not reach the rails"):
        write_cut(design, tmp_path / "robot.svg")
    with pytest.raises(ValueError, match=r"rail_width_m=0\.0 "):
        cut_contours(calibrated_design(), rail_width_m=0.0)
    assert list(tmp_path.iterdir()) == []


def test_a_link_below_the_cutters_narrowest_is_refused(tmp_path):
    design = calibrated_design().replace(
        {"mechanism.link_width_m": 0.35e-3, "limits.min_link_width_m": 0.4e-3}
    )
    with pytest.raises(
        ValueError, match=r"below the cutter's narrowest link, limits\.min_link_width_m=0\.0004"
    ):
        write_cut(design, tmp_path / "robot.dxf")
    assert not (tmp_path / "robot.dxf").exists()
