"""Independent numerical elastica under a uniform follower (pressure) line load.

Reference for the tests only: it imports nothing from ``bistable_robot`` (no beam.py, no
elliptic integrals) and shares no code with :mod:`elastica_reference`, so it can judge
the package's own loaded solver.

Units (nondimensional, as :mod:`elastica_reference`): length L (link length), force
EI/L**2, line load ``q_hat = q L**3/EI`` (q in N/m of current length), energy EI/L,
area L**2.

Problem. One link, clamped at the origin with tangent +x and at the guided end
``(x_end, y_end)`` with tangent +x. ``s`` in [0, 1] is the unstretched arc length,
``theta`` the tangent angle, ``n = (-sin theta, cos theta)`` the left normal. The load is
``f = -q n = q (sin theta, -cos theta)`` per current length: positive pushes the link
toward its right side, the side the shuttle moves to in the mechanism.

Equations (written from those statements). ``(nx, ny)`` is the internal force exerted on
``[0, s]`` by ``(s, 1]``; at ``s = 1`` it is ``(fx, fy)``, the force applied TO the link at
the guided end. With the axial force ``N = nx cos theta + ny sin theta``, the local
axial strain ``eps = rho N`` (``rho = EI/(EA L**2)``, 0 for inextensible) and the stretch
``lam = 1 + eps``, per unstretched length::

    theta' = m                                   (bending moment m = EI theta', unstretched)
    m'     = lam (nx sin theta - ny cos theta)   (moment balance, m' + r' x n = 0)
    x'     = lam cos theta,  y' = lam sin theta
    nx'    = -lam q sin theta,  ny' = lam q cos theta   (force balance, n' + lam f = 0)

Boundary conditions: ``theta = x = y = 0`` at s = 0; ``theta = 0, x = x_end, y = y_end``
at s = 1. Six states, six conditions, no unknown parameters; ``(fx, fy) = n(1)``.
(Since ``lam (sin, -cos) ds = (dy, -dx)``, ``n(s) = (fx, fy) + q (y_end - y, x - x_end)``
exactly, also with stretch: a self-check, not used by the solver.)

Energy. Strain energy ``U = 1/2 int m**2 ds + int eps**2/(2 rho) ds`` (bending on the
unstretched length, as :mod:`elastica_reference`). Load potential ``-q A`` with ``A`` the
signed area between the link and its chord, positive when the link bulges toward ``-n``
(the closed loop link-then-chord is then counter-clockwise):
``A = 1/2 int (x y' - y x') ds`` (the chord through the origin adds nothing). With both
ends fixed the load is conservative and the solutions are stationary points of
``U - q A``. When the guided end moves by ``dr``, the chord also sweeps the triangle
``1/2 r_end x dr``, which is in ``dA`` but is no work of the load on the link, so
``d(U - q A) = F . dr - q/2 r_end x dr``. Along the shuttle's line
``r_end x e_d = -cos th0`` (constant), so for the four links, with
``Pi = 4 (EI/L) (U - q_hat A)`` in J and d in m: ``dPi/dd = F_M + 2 q L cos th0``, not
``F_M``; the load's work potential ``-q_hat (A + cos(th0) d/(2 L))`` gives ``F_M``
exactly. At fixed d, ``dPi/dq = -4 A L**2`` (m**2), Pi being stationary in the shape.

Mechanism (geometry as ``bistable_robot.physics.mechanism``): the guided end is at
``(1 - d/L sin th0, -d/L cos th0)``, ``th0 = atan(h/span)``, and
``F_M = -4 (EI/L**2) (fx sin th0 + fy cos th0)`` in N. :func:`reference_loaded_force`
follows the branch from the unloaded two-inflection shape at d = h and marks with NaN
where the load makes the link snap (:func:`loaded_path`, :func:`lost_edges`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import simpson, solve_bvp

#: States: theta, m, x, y, nx, ny.
N_STATES = 6
#: Mesh (points over s in [0, 1]) every solve restarts from: a mesh refined for one end
#: position or load need not suit the next.
RESTART_MESH = 151
#: Largest change of theta (rad, max over s) accepted between consecutive continuation
#: steps. A snap to another branch changes theta by O(0.1-1) rad whatever the step; a
#: smooth branch changes by O(step). Jumps smaller than this are not detected.
MAX_THETA_CHANGE = 0.05
#: solve_bvp mesh limit during continuation (a converged link needs ~1000 nodes).
CONTINUATION_MAX_NODES = 3000
#: Smallest load step of a ramp, as a fraction of the load: the snap load where the
#: branch is lost is known to this (``load_reached_n_per_m``).
MIN_LOAD_STEP = 1e-2
#: Smallest displacement step along d, in units of h.
MIN_STEP_OVER_H = 1e-4
#: Longest displacement step along d, in units of h (as the package's continuation).
MAX_STEP_OVER_H = 0.05


def _rhs(rho, q):
    def rhs(s, y):
        theta, m, _, _, nx, ny = y
        c, sn = np.cos(theta), np.sin(theta)
        lam = 1.0 + rho * (nx * c + ny * sn)
        return np.vstack([m, lam * (nx * sn - ny * c), lam * c, lam * sn, -q * lam * sn, q * lam * c])

    return rhs


def _jac(rho, q):
    """Analytic df/dy, shape (6, 6, n): solve_bvp's finite differences are slower."""

    def jac(s, y):
        theta, _, _, _, nx, ny = y
        c, sn = np.cos(theta), np.sin(theta)
        axial = nx * c + ny * sn  # N, also d(transverse)/d(theta)
        transverse = nx * sn - ny * c
        lam = 1.0 + rho * axial
        lam_t = rho * (-nx * sn + ny * c)
        j = np.zeros((N_STATES, N_STATES, theta.size))
        j[0, 1] = 1.0
        j[1, 0] = lam_t * transverse + lam * axial
        j[1, 4] = rho * c * transverse + lam * sn
        j[1, 5] = rho * sn * transverse - lam * c
        dx = (lam_t * c - lam * sn, rho * c * c, rho * c * sn)  # d(lam cos)/d(theta, nx, ny)
        dy = (lam_t * sn + lam * c, rho * c * sn, rho * sn * sn)  # d(lam sin)/d(theta, nx, ny)
        for row, grad in ((2, dx), (3, dy), (4, tuple(-q * g for g in dy)), (5, tuple(q * g for g in dx))):
            j[row, 0], j[row, 4], j[row, 5] = grad
        return j

    return jac


def _bc(x_end, y_end):
    def bc(ya, yb):
        return np.array([ya[0], ya[2], ya[3], yb[0], yb[2] - x_end, yb[3] - y_end])

    return bc


def _bc_jac(ya, yb):
    dya, dyb = np.zeros((N_STATES, N_STATES)), np.zeros((N_STATES, N_STATES))
    dya[0, 0] = dya[1, 2] = dya[2, 3] = 1.0
    dyb[3, 0] = dyb[4, 2] = dyb[5, 3] = 1.0
    return dya, dyb


def _initial(guess):
    """``(s, states (6, n))`` from a result dict (of this module or of
    ``elastica_reference.solve_elastica``: 4 states plus the end force ``p``), from
    ``(s, states (4, n), p)`` or from ``(s, states (6, n))``."""
    if isinstance(guess, dict):
        s = np.linspace(0.0, 1.0, RESTART_MESH)
        y, p = guess["sol"](s), guess["p"]
    elif len(guess) == 3:
        s, y, p = guess
    else:
        (s, y), p = guess, None
    y = np.asarray(y, float)
    if y.shape[0] == 4:  # unloaded guess: constant internal force
        y = np.vstack([y, np.outer(np.asarray(p, float), np.ones(y.shape[1]))])
    return np.asarray(s, float), y


def solve_loaded(x_end, y_end, q_hat, guess, *, rho=0.0, tol=1e-8, max_nodes=100000):
    """Solve the clamped-clamped elastica under the follower load ``q_hat``.

    Args:
        x_end: Guided-end x (L).
        y_end: Guided-end y (L).
        q_hat: Line load ``q L**3/EI``; positive pushes toward ``-n`` (module docstring).
        guess: A previous result dict (this module's or ``solve_elastica``'s),
            ``(s, states (4, n), (fx, fy))`` or ``(s, states (6, n))``.
        rho: Axial compliance ``EI/(EA L**2)``; 0 for inextensible.
        tol: solve_bvp tolerance.
        max_nodes: solve_bvp mesh limit (a converged link needs ~1000; a failing solve
            runs until it reaches the limit, so continuation uses a small one).

    Returns:
        Dict with ``fx, fy`` (force on the link at the guided end, EI/L**2), ``energy``
        (bending + stretch, EI/L), ``area`` (L**2, positive bulging toward -n),
        ``load_potential = -q_hat * area`` (EI/L), ``success``, ``sol`` (callable of s
        giving the six states theta, m, x, y, nx, ny) and ``p = (fx, fy)``.
    """
    s, y = _initial(guess)
    sol = solve_bvp(
        _rhs(rho, q_hat),
        _bc(x_end, y_end),
        s,
        y,
        tol=tol,
        max_nodes=max_nodes,
        fun_jac=_jac(rho, q_hat),
        bc_jac=_bc_jac,
    )
    s_fine = np.linspace(0.0, 1.0, 4001)
    theta, m, x, yy, nx, ny = sol.sol(s_fine)
    eps = rho * (nx * np.cos(theta) + ny * np.sin(theta))
    energy = 0.5 * simpson(m * m, x=s_fine)
    if rho > 0:
        energy += simpson(eps * eps, x=s_fine) / (2.0 * rho)
    lam = 1.0 + eps
    area = 0.5 * simpson(lam * (x * np.sin(theta) - yy * np.cos(theta)), x=s_fine)
    fx, fy = float(nx[-1]), float(ny[-1])
    return {
        "fx": fx,
        "fy": fy,
        "energy": energy,
        "area": area,
        "load_potential": -q_hat * area,
        "success": bool(sol.success),
        "sol": sol.sol,
        "p": np.array([fx, fy]),
    }


def two_inflection_guess(x_end, y_end, amplitude=0.27, n=101):
    """Unloaded two-inflection (C-like) guess: a bump to the left of the chord, as
    ``elastica_reference.two_inflection_guess`` (written again here to share no code)."""
    s = np.linspace(0.0, 1.0, n)
    chord = math.atan2(y_end, x_end)
    theta = chord * (1.0 - np.cos(2 * np.pi * s)) + amplitude * np.sin(2 * np.pi * s)
    x = np.cumsum(np.cos(theta)) / n
    y = np.cumsum(np.sin(theta)) / n
    force = -4.0 * np.pi**2 * np.array([math.cos(chord), math.sin(chord)])
    states = np.vstack([theta, np.gradient(theta, s), x, y, np.outer(force, np.ones(n))])
    return s, states


_S_CHECK = np.linspace(0.0, 1.0, 201)


def _change(a, b):
    """Largest change of theta over s between two solutions, rad."""
    return float(np.max(np.abs(a["sol"](_S_CHECK)[0] - b["sol"](_S_CHECK)[0])))


def continue_path(solve, start, previous, targets, *, min_step):
    """Natural continuation in one scalar parameter with step halving.

    Args:
        solve: ``solve(value, guess) -> result`` at parameter ``value``.
        start: Parameter of ``previous``.
        previous: Accepted result at ``start``.
        targets: Increasing (or decreasing) parameter values to reach, from ``start`` on.
        min_step: Smallest step tried before the branch is declared lost.

    A step is accepted when solve_bvp succeeds and theta changes by at most
    :data:`MAX_THETA_CHANGE` from the previous accepted solution; otherwise it is halved.
    The branch is lost when the step falls below ``min_step``: then the remaining targets
    get None and the last accepted parameter is returned as the fold estimate.

    Returns:
        ``(results, lost_at)``: one result or None per target; ``lost_at`` is the last
        accepted parameter before the branch was lost (None if never lost).
    """
    out, here, step_cap = [], start, None
    for target in targets:
        while here != target:
            step = target - here
            value = target  # land on the target exactly, not on here + (target - here)
            if step_cap is not None and abs(step) > step_cap:
                step = math.copysign(step_cap, step)
                value = here + step
            trial = solve(value, previous)
            if trial["success"] and _change(trial, previous) <= MAX_THETA_CHANGE:
                here, previous = value, trial
                step_cap = None if step_cap is None else 2.0 * step_cap  # grow back
                continue
            step_cap = 0.5 * abs(step)
            if step_cap < min_step:
                return out + [None] * (len(targets) - len(out)), here
        out.append(previous)
    return out, None


class _Link:
    """One link of the mechanism ``params`` (geometry in m, see the module docstring of
    ``bistable_robot.physics.mechanism``): continuation in d and in q, counting solves."""

    def __init__(self, params, axial_stretch):
        self.length, self.h, self.th0 = params.link_length_m, params.bias_m, params.as_cut_angle_rad
        self.ei = params.bending_stiffness_n_m2
        self.rho = params.axial_compliance if axial_stretch else 0.0
        self.solves = 0

    def q_hat(self, line_load_n_per_m):
        return line_load_n_per_m * self.length**3 / self.ei

    def solve(self, d, q_hat, guess):
        """Solve at shuttle displacement d (m)."""
        self.solves += 1
        return solve_loaded(*self.end(d), q_hat, guess, rho=self.rho, max_nodes=CONTINUATION_MAX_NODES)

    def end(self, d):
        """Guided end (L) at displacement d (m) along ``e_d = -(sin th0, cos th0)``."""
        d_hat = d / self.length
        return 1.0 - d_hat * math.sin(self.th0), -d_hat * math.cos(self.th0)

    def force_n(self, res):
        """``F_M = -4 (EI/L**2) (fx sin th0 + fy cos th0)``, N; NaN for a lost result."""
        if res is None:
            return math.nan
        unit = 4.0 * self.ei / self.length**2
        return -unit * (res["fx"] * math.sin(self.th0) + res["fy"] * math.cos(self.th0))

    def start(self):
        """The unloaded two-inflection shape at d = h."""
        res = self.solve(self.h, 0.0, two_inflection_guess(*self.end(self.h)))
        if not res["success"]:
            raise RuntimeError("unloaded two-inflection shape at d = h not found")
        return res

    def ramp(self, d, unloaded, q_hat):
        """Load from 0 to q_hat with the shuttle held at d: ``(result or None, last load
        reached)``, the load in units of EI/L**3."""
        if q_hat == 0.0:
            return unloaded, 0.0
        found, lost = continue_path(
            lambda q, g: self.solve(d, q, g), 0.0, unloaded, [q_hat], min_step=MIN_LOAD_STEP * abs(q_hat)
        )
        return found[0], q_hat if lost is None else lost

    def along_d(self, d0, start, q_hat, wanted):
        """Continue ``start`` (at d0, m) to the displacements ``wanted`` (m) at fixed load:
        ``({d: result or None}, {"above"/"below": last d reached if lost, else None})``."""
        out, lost = {d0: start}, {}
        step = MAX_STEP_OVER_H * self.h
        for side, chosen in (("above", wanted[wanted > d0]), ("below", wanted[wanted < d0])):
            if chosen.size == 0:
                continue
            far = chosen.max() if side == "above" else chosen.min()
            # Requested points plus a backbone no coarser than MAX_STEP_OVER_H * h.
            backbone = np.linspace(d0, far, math.ceil(abs(far - d0) / step) + 1)[1:]
            pts = np.unique(np.concatenate([chosen, backbone]))
            pts = pts if side == "above" else pts[::-1]
            found, lost[side] = continue_path(
                lambda v, g: self.solve(v, q_hat, g), d0, start, list(pts), min_step=MIN_STEP_OVER_H * self.h
            )
            out.update(zip(pts.tolist(), found, strict=True))
        return out, lost


def loaded_path(params, d, line_load_n_per_m, *, axial_stretch, path="held"):
    """Follow one link of the mechanism under the follower load, with diagnostics.

    Both paths start from the unloaded two-inflection shape at ``d = h`` (from
    :func:`two_inflection_guess`), as ``test_mechanism.reference_force``:

    * ``path="held"`` (default): continue it along d at q = 0 (steps of at most
      :data:`MAX_STEP_OVER_H` h), then at each requested d ramp the load from 0 to q
      with the shuttle held there. The result at one d does not depend on the other
      points asked for: it is the equilibrium reached by loading the unloaded shape at
      that d (past the unloaded pitchfork near 1.3 h, that is the point-symmetric S-).
    * ``path="along_d"``: ramp the load from 0 to q at ``d = h``, then continue along d
      at fixed q outward from h in both directions. Once lost, all beyond is lost.

    Where the two both exist they are the same branch (tested). A branch is lost when
    no step down to :data:`MIN_STEP_OVER_H` h in d, or :data:`MIN_LOAD_STEP` q in load,
    is accepted by :func:`continue_path` (solve_bvp fails, or theta jumps by more than
    :data:`MAX_THETA_CHANGE`); the force is NaN there.

    Args:
        params: Object with ``bias_m, link_length_m, as_cut_angle_rad, axial_compliance,
            bending_stiffness_n_m2`` (e.g. ``bistable_robot.physics.mechanism.MechanismParams``).
        d: Shuttle displacements, m (array).
        line_load_n_per_m: q, N/m of current length (positive toward the shuttle motion).
        axial_stretch: Reissner rod with ``rho = params.axial_compliance`` if True.
        path: ``"held"`` or ``"along_d"``.

    Returns:
        Dict with ``force_n`` (F_M, N, NaN where lost), ``results`` (solve dicts or None,
        per d), ``q_hat`` (q L**3/EI), ``solves`` (solve_bvp calls) and

        * held: ``unloaded`` (per d, the q = 0 result), ``load_reached_n_per_m`` (per d:
          q, or the last load reached before the branch was lost: the snap load there,
          to within MIN_LOAD_STEP q);
        * along_d: ``lost_above_m`` / ``lost_below_m`` (last displacement reached going
          up / down from h, None if never lost), ``lost_in_load_n_per_m`` (last load
          reached at d = h if the ramp there was lost, else None).

    Raises:
        RuntimeError: If the unloaded shape itself is lost (a solver failure, not a
            fold: at q = 0 it is followed over [0.02 h, 1.8 h] in the tests).
    """
    d = np.asarray(d, float).ravel()
    link = _Link(params, axial_stretch)
    q_hat = link.q_hat(line_load_n_per_m)
    start, h = link.start(), link.h
    info = {"q_hat": q_hat}
    if path == "held":
        unloaded, lost = link.along_d(h, start, 0.0, d)
        if any(v is not None for v in lost.values()):
            raise RuntimeError(f"unloaded branch lost: {lost} m")
        info["unloaded"] = [unloaded[v] for v in d.tolist()]
        ramps = [link.ramp(v, u, q_hat) for v, u in zip(d.tolist(), info["unloaded"], strict=True)]
        per_d = [r for r, _ in ramps]
        info["load_reached_n_per_m"] = np.array([q for _, q in ramps]) / link.q_hat(1.0)
    elif path == "along_d":
        loaded, q_lost = link.ramp(h, start, q_hat)
        info["lost_in_load_n_per_m"] = None if loaded is not None else q_lost / link.q_hat(1.0)
        info["lost_above_m"] = info["lost_below_m"] = None
        per_d = [None] * d.size
        if loaded is not None:
            found, lost = link.along_d(h, loaded, q_hat, d)
            info["lost_above_m"], info["lost_below_m"] = lost.get("above"), lost.get("below")
            per_d = [found[v] for v in d.tolist()]
    else:
        raise ValueError(f"path={path!r}: expected 'held' or 'along_d'")
    info.update(force_n=np.array([link.force_n(r) for r in per_d]), results=per_d, solves=link.solves)
    return info


def lost_edges(params, d, line_load_n_per_m, *, axial_stretch, tol_over_h=2e-3):
    """Where the held-shuttle branch (:func:`loaded_path`) is lost, refined by bisection.

    Every pair of neighbours of the sorted grid ``d`` (m) with one end lost and the other
    not is bisected (the unloaded shape continued from the nearer end, then loaded)
    until the bracket is below ``tol_over_h * h``: there the snap load equals q.

    Returns:
        Dict with ``edges``: list of ``(d_kept, d_lost)`` brackets, m (in grid order),
        ``lost``: bool per grid point, ``solves``.
    """
    d = np.sort(np.asarray(d, float).ravel())
    info = loaded_path(params, d, line_load_n_per_m, axial_stretch=axial_stretch)
    link = _Link(params, axial_stretch)
    q_hat = info["q_hat"]
    lost = np.isnan(info["force_n"])
    edges = []
    for i in np.flatnonzero(lost[1:] != lost[:-1]):
        a, b = (i, i + 1) if not lost[i] else (i + 1, i)  # a kept, b lost
        (da, ua), db = (d[a], info["unloaded"][a]), d[b]
        while abs(db - da) > tol_over_h * link.h:
            mid = 0.5 * (da + db)
            found, gone = link.along_d(da, ua, 0.0, np.array([mid]))
            if gone.get("above") is not None or gone.get("below") is not None:
                raise RuntimeError(f"unloaded branch lost near d = {mid} m")
            um = found[mid]
            if link.ramp(mid, um, q_hat)[0] is not None:
                da, ua = mid, um
            else:
                db = mid
        edges.append((float(da), float(db)))
    return {"edges": edges, "lost": lost, "solves": info["solves"] + link.solves}


def reference_loaded_force(params, d, line_load_n_per_m, *, axial_stretch, path="held"):
    """F_M (N) of four links under the follower load q (N/m) at the displacements d (m).

    ``F_M = -4 (EI/L**2) (fx sin th0 + fy cos th0)``, positive while the links resist
    motion toward +d. Followed branch, and NaN where it is lost: :func:`loaded_path`.

    The link snaps by itself. The two-inflection shape bulges toward +n (away from the
    shuttle motion), so a positive load presses on its convex side: a shallow arch under
    pressure, which snaps at a limit load even with the shuttle held. That snap load is
    largest in mid-stroke, where the chord is shortest (the arch deepest), and falls to
    zero at the unloaded shape changes (the pitchfork near 1.3 h and, with stretch, the
    sway buckling near pi**2 w**2/(3 h)), where the load breaks the symmetry between the
    two shapes meeting there. So NaN appears first next to those, then over the whole
    middle of the stroke. Measured with axial stretch (held path): the snap load at
    d = h is 2.45 N/m for w = 0.35 mm, h = 4 mm; at 13.8 N/m a soft link (w = 0.35 mm,
    h = 4.5 mm) loses the continued branch over much of the stroke, d in [0.023 h,
    1.329 h] (its snap load peaks at 8.1 N/m near d = 0.3 h). With ``path="along_d"``
    such a load loses the branch already at d = h, so everything is NaN.

    Lost intervals in units of h (held path, axial stretch, :func:`lost_edges` on 37
    points over [0.02 h, 1.8 h], edges to 0.002 h; at 2 N/m the strip next to the sway
    buckling is narrower than that grid and was found on a 0.005 h grid):

    ============  =========================  ===========================  ===============
    w, h (mm)     2 N/m                      7 N/m                        13.8 N/m
    ============  =========================  ===========================  ===============
    0.35, 4       0.027-0.054, 1.049-1.305   0.027-0.290, 0.417-1.307     0.027-1.322
    0.35, 4.5     0.021-0.043, 1.076-1.308   0.023-0.164, 0.594-1.314     0.023-1.329
    0.6, 4        0.082-0.099, 1.169-1.249   0.078-0.130, 1.041-1.249     0.078-0.172,
                                                                          0.885-1.252
    0.6, 4.5      0.062-0.077, 1.194-1.269   0.063-0.100, 1.081-1.265     0.061-0.129,
                                                                          0.947-1.271
    ============  =========================  ===========================  ===============
    """
    return loaded_path(params, d, line_load_n_per_m, axial_stretch=axial_stretch, path=path)["force_n"]
