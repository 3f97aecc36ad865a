"""What the videos draw, as plain geometry: link shapes, membrane sectors, ruler, colours (no MuJoCo).

Everything is in SI units (m, V) and in the frame body's coordinates of ``models/robot_core.xml``:
x the crawl axis (the shuttle's slide, ``+u``), y across it, z up from the substrate.
:mod:`bistable_robot.show.render` turns these arrays into MuJoCo scene geoms.

Where the mechanism sits. Each link runs across the motion axis, from the frame (its fixed
end) to a corner of the shuttle (its guided end): two links on each side of the shuttle
(``y > 0`` and ``y < 0``), one at each of the shuttle's edges along x, their outer edges flush
with it (the design gives no spacing; :mod:`bistable_robot.physics.bidea`: "each side of the shuttle
has two links with a strip of membrane between them"). The model places the shuttle's body at
the frame's centre at bonding, where the design's shuttle is cut ``a5 - h`` off centre
(:attr:`bistable_robot.physics.bidea.BiDEA.membrane_geometry`); the drawing keeps the model's bodies
and hangs each link from its shuttle corner, so the links' frame ends sit ``a5 - h`` ahead of
the frame's centre line. Only the picture's placement differs; the shapes are the solver's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bistable_robot.physics import beam, mechanism
from bistable_robot.physics.bidea import BiDEA

LINK_POINTS = 17
"""Points along each drawn link (16 capsules): the bent shape reads smooth at 640 px."""
GRID_POINTS = 61
"""Shuttle displacements at which the link shapes are solved once per video (0.12 mm apart on
the calibrated design's 7.5 mm of travel); frames interpolate between them."""
MAX_SECTOR_VOLTAGE_V = 4000.0
"""Sector voltage (V) drawn at full colour: the gait's 4 kV."""


def link_centreline_m(solution: beam.LinkSolution, params: mechanism.MechanismParams, n: int = LINK_POINTS):
    """Centreline of one link in its as-cut frame (m): fixed end at the origin, as cut along +x.

    :func:`bistable_robot.physics.beam.link_shape` integrates the solution's tangent angle along the
    arc; it is in units of the effective length ``L (1 + stretch)``, scaled here to metres.

    Args:
        solution: A link equilibrium (e.g. from :func:`bistable_robot.physics.mechanism.stable_path`).
        params: The mechanism it belongs to (its as-cut link length ``L``).
        n: Points along the link, >= 2.

    Returns:
        Array (n, 2), m: ``(x, y)`` from the fixed end (0, 0) to the guided end.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ValueError(f"n={n!r} is not allowed; it must be an integer >= 2 (points along the link)")
    shape = beam.link_shape(solution, n)
    scale = params.link_length_m * (1.0 + solution.stretch)
    return scale * np.column_stack([shape["x"], shape["y"]])


@dataclass(frozen=True)
class LinkShapes:
    """The four links' bent shapes over the shuttle's travel, solved once and interpolated.

    Attributes:
        u_m: Shuttle displacements (m) of the grid, increasing, shape (g,).
        offsets_m: Each grid shape relative to its guided end, in the frame body's axes for
            the links on the ``+y`` side: shape (g, n, 2), ``(dx, dy)`` (m); ``dy >= 0``
            toward the frame.
        shuttle_half_m: Half the shuttle's side (m): the guided ends sit at ``y = +-this``.
        link_x_m: x of the guided ends relative to the shuttle's centre (m), shape (2,).
        link_width_m: The links' in-plane width (m), for the drawn thickness.
        frame_half_m: Half the frame's inner side (m).
    """

    u_m: np.ndarray
    offsets_m: np.ndarray
    shuttle_half_m: float
    link_x_m: np.ndarray
    link_width_m: float
    frame_half_m: float

    @classmethod
    def solve(cls, actuator: BiDEA, u_range_m: tuple[float, float], points: int = GRID_POINTS) -> LinkShapes:
        """Solve the stable link shapes at ``points`` shuttle displacements over ``u_range_m``.

        Args:
            actuator: The Bi-DEA (its mechanism, bonded state and link model).
            u_range_m: ``(low, high)`` shuttle displacement (m) from the bonded position, e.g.
                the shuttle joint's range (the links' stops).
            points: Grid size, >= 2 (cost: about 10 ms a point).
        """
        low, high = (float(v) for v in u_range_m)
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ValueError(
                f"u_range_m={u_range_m!r} is not allowed; it must be finite (low, high) m, low < high"
            )
        if isinstance(points, bool) or not isinstance(points, int) or points < 2:
            raise ValueError(f"points={points!r} is not allowed; it must be an integer >= 2")
        params = actuator.mechanism
        u = np.linspace(low, high, points)
        path = mechanism.stable_path(
            actuator.mechanism_displacement(u), params, axial_stretch=actuator.axial_stretch
        )
        th0 = params.as_cut_angle_rad
        # Along the motion axis (+d) and along the span (frame -> shuttle), in the as-cut frame.
        along, span = np.array([-math.sin(th0), -math.cos(th0)]), np.array([math.cos(th0), -math.sin(th0)])
        fine = 4 * (LINK_POINTS - 1) + 1
        straight = np.linspace(0.0, 1.0, LINK_POINTS)[:, None] * [params.link_length_m, 0.0]
        offsets = []
        for solution in path.solutions:
            # None: the straight as-cut state a1 (d = 0 exactly). Integrated on 4 times the drawn
            # points: the guided end then lands within 3e-4 L of its target instead of 2.4e-3 L.
            line = straight if solution is None else link_centreline_m(solution, params, fine)[::4]
            rel = (line - line[-1])[::-1]  # from the guided end (0, 0) to the frame end
            # +d is `direction` times +x; the span runs toward -y on the +y side.
            offsets.append(np.column_stack([actuator.direction * (rel @ along), -(rel @ span)]))
        geometry = actuator.geometry
        half = 0.5 * geometry.shuttle_length_m
        edge = half - 0.5 * params.link_width_m
        return cls(
            u_m=u,
            offsets_m=np.array(offsets),
            shuttle_half_m=half,
            link_x_m=np.array([-edge, edge]),
            link_width_m=params.link_width_m,
            frame_half_m=0.5 * geometry.frame_length_m,
        )

    def links_at(self, u_m: float) -> np.ndarray:
        """The four links' centrelines at shuttle displacement ``u_m`` (m), frame body coordinates.

        Linear interpolation between the grid's shapes (clipped to its range).

        Returns:
            Array (4, n, 2), m: links at (shuttle's -x edge, +y side), (+x edge, +y side),
            (-x edge, -y side), (+x edge, -y side); each from its guided end to its frame end.
        """
        u = float(np.clip(u_m, self.u_m[0], self.u_m[-1]))
        k = int(np.clip(np.searchsorted(self.u_m, u) - 1, 0, len(self.u_m) - 2))
        t = (u - self.u_m[k]) / (self.u_m[k + 1] - self.u_m[k])
        rel = (1.0 - t) * self.offsets_m[k] + t * self.offsets_m[k + 1]
        links = []
        for side in (1.0, -1.0):
            for x in self.link_x_m:
                links.append(np.column_stack([u + x + rel[:, 0], side * (self.shuttle_half_m + rel[:, 1])]))
        return np.array(links)


def sector_triangles(links: np.ndarray, u_m: float, shuttle_half_m: float, frame_half_m: float):
    """The membrane's two sectors as triangles, bounded by the frame, the links and the shuttle.

    Sector I lies on the ``+x`` side of the shuttle (the ``+u`` side, :mod:`bistable_robot.physics.dea`),
    Sector II on the ``-x`` side; the strips between the two links of a side are neither.

    Args:
        links: Output of :meth:`LinkShapes.links_at`, (4, n, 2) m.
        u_m: Shuttle displacement (m).
        shuttle_half_m, frame_half_m: Half sides (m) of the shuttle and the frame's inside.

    Returns:
        ``(sector_i, sector_ii)``, each an array (k, 3, 2) of triangles' corners (m).
    """
    sectors = []
    for sign, top, bottom in ((1.0, links[1], links[3]), (-1.0, links[0], links[2])):
        # The sector's inner boundary from y = -frame to +frame: link, shuttle edge, link.
        edge_x = u_m + sign * shuttle_half_m
        boundary = np.concatenate([bottom[::-1], [[edge_x, -shuttle_half_m], [edge_x, shuttle_half_m]], top])
        outer = np.column_stack([np.full(len(boundary), sign * frame_half_m), boundary[:, 1]])
        quads = np.stack([boundary[:-1], boundary[1:], outer[1:], outer[:-1]], axis=1)
        sectors.append(np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]))
    return sectors[0], sectors[1]


def sector_label_points(u_m: float, shuttle_half_m: float, frame_half_m: float) -> np.ndarray:
    """Where the names "I" and "II" go (m, frame body), shape (2, 2): mid-way along x between the
    shuttle's edge and the frame in each sector (:func:`sector_triangles`), and 0.6 of the way
    from the crawl axis to the frame's +y side, clear of the three pads on the axis (12.5 mm in
    radius on the calibrated design)."""
    x_i = 0.5 * (u_m + shuttle_half_m + frame_half_m)
    x_ii = 0.5 * (u_m - shuttle_half_m - frame_half_m)
    y = 0.6 * frame_half_m
    return np.array([[x_i, y], [x_ii, y]])


def ruler_ticks(start_m: float, stop_m: float) -> list[tuple[float, int]]:
    """Millimetre ticks over ``[start_m, stop_m]``: ``(x, rank)`` with rank 0 every mm, 1 every
    5 mm and 2 every 10 mm (for longer ticks)."""
    if not (math.isfinite(start_m) and math.isfinite(stop_m) and start_m < stop_m):
        raise ValueError(
            f"start_m={start_m!r}, stop_m={stop_m!r} are not allowed; they must be finite, start < stop"
        )
    first, last = math.ceil(start_m * 1e3 - 1e-9), math.floor(stop_m * 1e3 + 1e-9)
    return [(mm * 1e-3, 2 if mm % 10 == 0 else 1 if mm % 5 == 0 else 0) for mm in range(first, last + 1)]


def _blend(low, high, t: float) -> np.ndarray:
    t = min(max(float(t), 0.0), 1.0)
    return (1.0 - t) * np.asarray(low, np.float32) + t * np.asarray(high, np.float32)


SECTOR_OFF_RGBA = (0.6, 0.7, 0.85, 0.35)
SECTOR_ON_RGBA = (0.95, 0.1, 0.55, 0.65)
PAD_OFF_RGBA = (0.35, 0.35, 0.4, 1.0)
PAD_ON_RGBA = (1.0, 0.6, 0.0, 1.0)


def sector_rgba(voltage_v: float) -> np.ndarray:
    """A sector's colour (RGBA, 0-1) at ``voltage_v``: pale and clear at 0 V, magenta at 4 kV."""
    return _blend(SECTOR_OFF_RGBA, SECTOR_ON_RGBA, voltage_v / MAX_SECTOR_VOLTAGE_V)


def pad_rgba(level: float) -> np.ndarray:
    """A pad's colour (RGBA, 0-1) at adhesion level ``level``: grey at 0, orange at 1 and above."""
    return _blend(PAD_OFF_RGBA, PAD_ON_RGBA, level)
