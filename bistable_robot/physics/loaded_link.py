"""One fixed-guided link under the membrane's line load: the loaded elastica, by collocation.

The membrane is bonded along each link as well as to the shuttle, so where the two sectors'
tensions differ the link carries a distributed load normal to itself: a follower load, like a
pressure, of ``q`` N per metre of link. With it the link has no elliptic-integral solution;
this module solves it by spectral collocation and Newton's method (:func:`solve`), continued
in ``q`` from the unloaded elliptic solution of :mod:`bistable_robot.physics.beam`.

Units and frame as :mod:`bistable_robot.physics.beam`: lengths in ``L``, forces in ``EI/L**2``, the load
as ``q_hat = q L**3/EI``, energies in ``EI/L``. Fixed end at the origin, guided end at
``(x_b, y_b)``, both clamped along +x. ``q_hat > 0`` pushes the link toward ``-n``, with
``n = (-sin theta, cos theta)`` its left normal: the side toward which the shuttle moves with
+d (``-y`` in the beam frame), so a positive load drives the shuttle toward +d.

Equations, in the unstretched arc length ``S`` in [0, 1], with the mean-strain surrogate of
:mod:`bistable_robot.physics.beam` (a uniform axial strain ``eps``, bending measured on the
unstretched length; ``eps = 0`` for an inextensible link)::

    theta' = m                                  x' = (1 + eps) cos theta
    m'     = (1 + eps) (Fx sin theta - Fy cos theta)    y' = (1 + eps) sin theta
    F(S)   = (fx + q_hat (y_b - y), fy - q_hat (x_b - x))

``F(S)`` is the internal force on the part ``[0, S]`` from the rest, ``(fx, fy)`` its value at
the guided end (the force on the link there); it varies along ``S`` because ``F' = q_hat
(-y', x')`` integrates in closed form. The load is conservative (a pressure on a curve with
fixed ends): its potential is ``-q_hat A``, with ``A`` the signed area between the link and its
chord, positive when the link bulges toward ``-n``. Total potential energy
``Pi = U - q_hat A``, ``U = 1/2 int m**2 dS + eps**2/(2 rho)``; ``eps`` minimises it::

    eps (1 + eps) / rho = (fx, fy) . (x_b, y_b) + 2 q_hat A

Stability: the second variation of ``Pi`` over angle perturbations ``eta`` at fixed ``eps``
(the axial mode is far stiffer), with ``eta(0) = eta(1) = 0`` and the guided end held::

    Q[eta] = int eta'**2 + (1 + eps) (F_end . t) eta**2 dS
             + q_hat (1 + eps)**2 int int_{S' < S} sin(theta - theta') (eta - eta')**2

``F_end`` is the Lagrange multiplier of the end constraint (the end force, not the internal
force). At ``q_hat = 0`` this is :func:`bistable_robot.physics.beam.stability_margin` term by term.

A shallow arch under pressure snaps through: with the shuttle held, a large enough load makes
the continued branch fold (its margin reaches zero). :func:`continue_in_load` stops there and
says so; what the link does past a fold is the caller's to state.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from bistable_robot.physics import beam
from bistable_robot.util.errors import NoSolutionError

#: Chebyshev nodes on the link (the solution is a degree-NODES polynomial in S).
NODES = 64
#: Newton stops when the largest update of (theta, forces, strain) is below this.
NEWTON_TOLERANCE = 1e-10
NEWTON_ITERATIONS = 30
#: Largest load step of the continuation, in ``q_hat``.
MAX_LOAD_STEP = 40.0


@functools.lru_cache(maxsize=8)
def _operators(n: int):
    """Chebyshev-Lobatto nodes ``S`` in [0, 1] (ascending), the second-derivative matrix,
    the cumulative-integral matrix ``Q`` (``(Q f)_j = int_0^S_j f``, exact for the
    interpolating polynomial of ``f``) and the first-derivative matrix."""
    x = np.cos(np.pi * np.arange(n + 1) / n)  # 1 .. -1
    s = 0.5 * (1.0 - x)  # 0 .. 1
    c = np.ones(n + 1)
    c[[0, -1]] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    dx = x[:, None] - x[None, :]
    d = np.outer(c, 1.0 / c) / (dx + np.eye(n + 1))
    d -= np.diag(d.sum(axis=1))
    d_s = -2.0 * d  # dS = -dx/2
    vander = np.polynomial.chebyshev.chebvander(x, n)
    antiderivative = np.stack(
        [
            np.polynomial.chebyshev.chebval(x, np.polynomial.chebyshev.chebint(np.eye(n + 1)[k], lbnd=1.0))
            for k in range(n + 1)
        ],
        axis=1,
    )
    q = -0.5 * antiderivative @ np.linalg.inv(vander)  # int_0^S f dS = -1/2 int_1^x f dx
    d2 = d_s @ d_s
    for a in (s, d2, q, d_s):
        a.setflags(write=False)
    return s, d2, q, d_s


class _Equations:
    """Residuals and Jacobian of the loaded link on the nodes (module docstring's equations).

    Unknowns ``z = (theta_1 .. theta_{n-1}, fx, fy[, eps])``; ``theta_0 = theta_n = 0``.
    Rows: ``theta'' - (1 + eps)(Fx sin theta - Fy cos theta)`` at the interior nodes, the
    guided end's position, and (extensible) the strain condition.
    """

    def __init__(self, x_b: float, y_b: float, q: float, rho: float, n: int):
        self.x_b, self.y_b, self.q, self.rho, self.n = x_b, y_b, q, rho, n
        self.s, self.d2, self.cum, _ = _operators(n)
        self.weights = self.cum[-1]

    def unpack(self, z):
        theta = np.concatenate([[0.0], z[: self.n - 1], [0.0]])
        eps = z[self.n + 1] if self.rho > 0.0 else 0.0
        return theta, z[self.n - 1], z[self.n], eps

    def evaluate(self, z):
        n, q, cum = self.n, self.q, self.cum
        theta, fx, fy, eps = self.unpack(z)
        grow = 1.0 + eps
        cos, sin = np.cos(theta), np.sin(theta)
        x, y = grow * (cum @ cos), grow * (cum @ sin)
        f_x = fx + q * (self.y_b - y)
        f_y = fy - q * (self.x_b - x)
        g = grow * (f_x * sin - f_y * cos)
        area = 0.5 * grow * (self.weights @ (x * sin - y * cos))
        inner = slice(1, n)
        rows = [(self.d2 @ theta - g)[inner], [x[-1] - self.x_b, y[-1] - self.y_b]]
        if self.rho > 0.0:
            rows.append([eps * grow - self.rho * (fx * self.x_b + fy * self.y_b + 2.0 * q * area)])
        residual = np.concatenate(rows)
        # Jacobian, analytic: theta enters g directly and through x(theta), y(theta).
        axial = f_x * cos + f_y * sin
        coupling = q * grow * grow * cum * np.sin(theta[None, :] - theta[:, None])
        dg_dtheta = grow * np.diag(axial) + coupling
        jac_theta = (self.d2 - dg_dtheta)[inner][:, inner]
        end_x = -grow * (self.weights * sin)[inner]
        end_y = grow * (self.weights * cos)[inner]
        cols = np.zeros((residual.size, 3 if self.rho > 0.0 else 2))
        cols[: n - 1, 0] = -(grow * sin)[inner]
        cols[: n - 1, 1] = (grow * cos)[inner]
        top = np.vstack([jac_theta, end_x, end_y])
        if self.rho > 0.0:
            dg_deps = g / grow + grow * (-q * y / grow * sin - q * x / grow * cos)
            cols[: n - 1, 2] = -dg_deps[inner]
            cols[n - 1, 2] = x[-1] / grow
            cols[n, 2] = y[-1] / grow
            # d area / d theta_k and d eps: area = 1/2 grow w.(x sin - y cos), x, y = grow Q(cos, sin).
            d_area = (
                0.5
                * grow
                * grow
                * (
                    self.weights * (x * cos + y * sin) / grow
                    + (self.weights * sin) @ cum * (-sin)
                    - (self.weights * cos) @ cum * cos
                )
            )
            strain_row = -self.rho * 2.0 * q * d_area[inner]
            top = np.vstack([top, strain_row])
            cols[n + 1, 0] = -self.rho * self.x_b
            cols[n + 1, 1] = -self.rho * self.y_b
            cols[n + 1, 2] = 1.0 + 2.0 * eps - self.rho * 2.0 * q * (2.0 * area / grow)
        jacobian = np.hstack([top, cols])
        return residual, jacobian, (theta, fx, fy, eps, x, y, area)


def _newton(eqs: _Equations, z: np.ndarray):
    """Newton's method from ``z``; the solution vector, or None if it does not converge."""
    for _ in range(NEWTON_ITERATIONS):
        residual, jacobian, _ = eqs.evaluate(z)
        if not np.all(np.isfinite(residual)):
            return None
        try:
            step = np.linalg.solve(jacobian, -residual)
        except np.linalg.LinAlgError:
            return None
        z = z + step
        if np.max(np.abs(step)) <= NEWTON_TOLERANCE * max(1.0, np.max(np.abs(z))):
            return z
    return None


@dataclass(frozen=True)
class LoadedLinkSolution:
    """One equilibrium of the loaded link (nondimensional, see the module docstring).

    Attributes:
        load: ``q_hat = q L**3/EI``.
        force_x: Force on the link at the guided end, x, ``EI/L**2``.
        force_y: Same, y.
        stretch: Uniform axial strain ``eps`` (0 inextensible).
        bending_energy: ``1/2 int m**2 dS``, ``EI/L``.
        area: Signed area between the link and its chord, ``L**2``.
        rho: Axial compliance it was solved with.
        x: Guided-end x, ``L``.
        y: Guided-end y, ``L``.
        theta: Tangent angle at the Chebyshev nodes (:func:`nodes`), rad, shape (NODES + 1,).
    """

    load: float
    force_x: float
    force_y: float
    stretch: float
    bending_energy: float
    area: float
    rho: float
    x: float
    y: float
    theta: np.ndarray = field(repr=False, compare=False)

    @property
    def energy(self) -> float:
        """Strain energy ``U`` (bending plus axial), ``EI/L``."""
        axial = self.stretch**2 / (2.0 * self.rho) if self.rho > 0.0 else 0.0
        return self.bending_energy + axial

    @property
    def potential(self) -> float:
        """``Pi = U - q_hat A`` (the load's potential closed along the chord), ``EI/L``."""
        return self.energy - self.load * self.area

    def shape(self, s) -> np.ndarray:
        """Tangent angle (rad) at arc lengths ``s`` in [0, 1]: the collocation polynomial."""
        from scipy.interpolate import BarycentricInterpolator

        return BarycentricInterpolator(nodes(self.theta.size - 1), self.theta)(s)


def nodes(n: int = NODES) -> np.ndarray:
    """The Chebyshev-Lobatto nodes ``S`` in [0, 1], ascending."""
    return _operators(n)[0]


def guess_from_elliptic(sol: beam.LinkSolution, rho: float, n: int = NODES) -> np.ndarray:
    """Newton's starting vector from an unloaded elliptic solution (its shape on the nodes)."""
    shape = beam.link_shape(sol, 8 * n + 1)
    theta = np.interp(nodes(n), shape["s"], shape["theta"])
    return np.concatenate([theta[1:-1], [sol.force_x, sol.force_y], [sol.stretch] if rho > 0.0 else []])


def _vector(sol: LoadedLinkSolution) -> np.ndarray:
    extra = [sol.stretch] if sol.rho > 0.0 else []
    return np.concatenate([sol.theta[1:-1], [sol.force_x, sol.force_y], extra])


def solve(x_b: float, y_b: float, load: float, guess, *, rho: float = 0.0) -> LoadedLinkSolution | None:
    """Solve the loaded link by Newton's method on the Chebyshev collocation, from a guess.

    Spectral collocation (``theta`` a polynomial of degree :data:`NODES`) with an analytic
    Jacobian, written here rather than taken from :func:`scipy.integrate.solve_bvp`: that
    solved the same equations to forces 1e-7 apart some 10 to 30 times slower (10-30 ms a
    solve against about 1 ms), which a table of a few thousand solves per design cannot
    afford; the tests hold it against an independent solve_bvp rod.

    Args:
        x_b: Guided-end x, ``L``.
        y_b: Guided-end y, ``L``.
        load: ``q_hat = q L**3/EI``.
        guess: A :class:`LoadedLinkSolution` (continuation) or a starting vector
            (:func:`guess_from_elliptic`).
        rho: Axial compliance ``EI/(EA L**2)``; 0 for an inextensible link.

    Returns:
        The solution, or None if Newton's method did not converge.
    """
    z0 = _vector(guess) if isinstance(guess, LoadedLinkSolution) else np.asarray(guess, float)
    eqs = _Equations(x_b, y_b, load, rho, NODES)
    z = _newton(eqs, z0)
    if z is None:
        return None
    _, _, (theta, fx, fy, eps, _, _, area) = eqs.evaluate(z)
    if not (abs(eps) < 0.5 and np.max(np.abs(theta)) < 2.0 * math.pi):
        return None  # Newton wandered to a root no link reaches (a far guess): not this branch
    moment = _operators(NODES)[3] @ theta
    return LoadedLinkSolution(
        load=load,
        force_x=float(fx),
        force_y=float(fy),
        stretch=float(eps),
        bending_energy=float(0.5 * eqs.weights @ (moment * moment)),
        area=float(area),
        rho=rho,
        x=x_b,
        y=y_b,
        theta=theta,
    )


@functools.lru_cache(maxsize=32)
def _to_gauss(n: int, panels: int) -> np.ndarray:
    """Interpolation matrix from the collocation nodes to the stability check's Gauss nodes."""
    from scipy.interpolate import BarycentricInterpolator

    matrix = BarycentricInterpolator(nodes(n), np.eye(n + 1))(beam._gauss_nodes(panels)[0])
    matrix.setflags(write=False)
    return matrix


def stability_margin(sol: LoadedLinkSolution, modes: int = 24) -> float:
    """Lowest eigenvalue of the second variation ``Q`` (module docstring) under the end
    constraints, in the normalisation of :func:`bistable_robot.physics.beam.stability_margin`
    (sine modes on composite Gauss nodes, projected on the constraints' null space).
    Positive means stable."""
    from scipy.linalg import eigh, null_space

    grow = 1.0 + sol.stretch
    end_force = math.hypot(sol.force_x, sol.force_y)
    alpha = grow * (end_force + abs(sol.load))
    panels = max(5, math.ceil(6.0 * math.sqrt(alpha) / 32))  # as beam: nodes per boundary layer
    _, wq = beam._gauss_nodes(panels)
    theta = _to_gauss(sol.theta.size - 1, panels) @ sol.theta
    basis, diagonal = beam._sine_basis(panels, modes)
    axial = grow * (sol.force_x * np.cos(theta) + sol.force_y * np.sin(theta))
    q = diagonal + basis.T @ (basis * (axial * wq)[:, None])
    if sol.load != 0.0:
        # The load's term, q (1 + eps)**2 int int_{S'<S} sin(theta - theta') (eta - eta')**2,
        # as basis' (diag(rows + columns) - (K + K')) basis with K the weighted lower triangle;
        # halved like the rest of the matrix (Q = 2 q).
        kernel = np.tril(np.sin(theta[:, None] - theta[None, :]), -1) * np.outer(wq, wq)
        both = kernel + kernel.T
        weight = 0.5 * sol.load * grow * grow
        q = q + weight * (basis.T @ (basis * both.sum(axis=1)[:, None]) - basis.T @ both @ basis)
    rows = np.stack([basis.T @ (np.sin(theta) * wq), basis.T @ (np.cos(theta) * wq)])
    norms = np.linalg.norm(rows, axis=1)
    rows = rows[norms > 1e-250] / norms[norms > 1e-250, None]
    z = null_space(rows)
    return float(2.0 * eigh(z.T @ q @ z, eigvals_only=True)[0])


def _mirror(sol: beam.LinkSolution) -> beam.LinkSolution:
    """The C shape's mirror image (``phi1 -> pi - phi1``): same force and energy, opposite
    area. Unloaded, beam returns one of the two; a load picks the one that bulges with it."""
    phi1 = math.pi - sol.phi1
    return dataclasses.replace(sol, phi1=phi1, phi2=phi1 + 2.0 * math.pi)


def _straight(x_b: float, rho: float, n: int = NODES) -> np.ndarray:
    """Starting vector for the straight as-cut link (stretched to ``x_b``)."""
    return np.concatenate([np.zeros(n - 1), [0.0, 0.0], [x_b - 1.0] if rho > 0.0 else []])


def start(sol: beam.LinkSolution | None, x_b: float, y_b: float, sign: float, rho: float):
    """Collocation guess at zero load for a continuation toward loads of ``sign``.

    ``sol`` is the unloaded followed solution (None: the straight as-cut link). Of the C
    shape's two mirror images the one whose area has the load's sign is taken: it has the
    lower potential ``U - q A`` for every load of that sign, and it stiffens under the load,
    while the other is pushed against its bulge and snaps through (it folds a few N/m on).
    """
    if sol is None:
        return _straight(x_b, rho)
    if sol.branch == "C" and _c_area_sign(sol) * sign < 0.0:
        sol = _mirror(sol)
    return guess_from_elliptic(sol, rho)


def _c_area_sign(sol: beam.LinkSolution) -> float:
    """Sign of the area between a C shape and its chord."""
    shape = beam.link_shape(sol, 401)
    return math.copysign(
        1.0,
        np.trapezoid(shape["x"] * np.sin(shape["theta"]) - shape["y"] * np.cos(shape["theta"]), shape["s"]),
    )


def walk(
    sol: LoadedLinkSolution,
    x_b: float,
    y_b: float,
    load: float,
    *,
    max_end_step: float = math.inf,
    max_load_step: float = MAX_LOAD_STEP,
) -> LoadedLinkSolution:
    """Natural continuation from ``sol`` along the straight line to the guided end ``(x_b, y_b)``
    (``L``) under ``load`` (``q_hat``), in equal substeps of at most ``max_end_step`` (in ``L``)
    and ``max_load_step``, their number doubled where Newton's method does not converge.

    Raises:
        NoSolutionError: No converged substep at 4096 substeps: the shape folds (the link
            snaps through); the message says how far along it got.
    """
    start = np.array([sol.x, sol.y, sol.load])
    end = np.array([x_b, y_b, load])
    if np.array_equal(start, end):
        return sol
    n = max(
        1, math.ceil(max(math.hypot(*(end - start)[:2]) / max_end_step, abs(load - sol.load) / max_load_step))
    )
    done = 0.0
    while done < 1.0:
        t = min(1.0, done + 1.0 / n)
        x, y, q = start + t * (end - start)
        trial = solve(x, y, q, sol, rho=sol.rho)
        if trial is None:
            n *= 2
            if n > 4096:
                x, y, q = start + done * (end - start)
                raise NoSolutionError(
                    f"the loaded link folds (snaps through) at ({x:.6g}, {y:.6g}) L, q_hat={q:.6g}: "
                    f"no equilibrium continues its shape toward ({x_b:.6g}, {y_b:.6g}) L, q_hat={load:.6g}"
                )
            continue
        sol, done = trial, t
    return sol


def continue_in_load(guess, x_b: float, y_b: float, loads, *, rho: float = 0.0) -> list[LoadedLinkSolution]:
    """Natural continuation from zero load through ``loads`` (``q_hat``, one sign, |q| rising),
    by :func:`walk`. Every returned solution is checked for stability.

    Raises:
        NoSolutionError: Where the branch folds (the link snapping through) or its stability
            margin falls below :data:`bistable_robot.physics.beam.STABILITY_TOLERANCE`.
    """
    current = solve(x_b, y_b, 0.0, guess, rho=rho)
    if current is None:
        raise NoSolutionError(
            f"the unloaded link at ({x_b:.6g}, {y_b:.6g}) L did not converge from its elliptic shape"
        )
    out = []
    for target in loads:
        current = walk(current, x_b, y_b, target)
        margin = stability_margin(current)
        if margin <= beam.STABILITY_TOLERANCE:
            raise NoSolutionError(
                f"the loaded link at ({x_b:.6g}, {y_b:.6g}) L is unstable at q_hat={target:.6g} "
                f"(margin {margin:.3g}): it snaps through before this load"
            )
        out.append(current)
    return out
