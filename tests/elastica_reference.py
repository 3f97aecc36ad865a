"""Independent numerical elastica for the tests (no elliptic integrals, no beam.py).

Two references for a link clamped along +x at the origin and at ``(x_end, y_end)``, in
the units of ``bistable_robot.physics.beam`` (length L, force EI/L**2, energy EI/L):

* :func:`solve_elastica`: ``scipy.integrate.solve_bvp`` on ``theta, m = theta', x, y``
  with the end force ``(fx, fy)`` as unknown parameters. With ``rho = EI/(EA L**2) > 0``
  it is the extensible (Reissner) rod with the local axial strain ``N(s)/EA``, not the
  mean-strain surrogate of the beam module.
* :func:`minimise_rod`: direct minimisation of a discretised rod energy with the end
  position as equality constraints (SLSQP): whatever it converges to is a local minimum.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import simpson, solve_bvp
from scipy.optimize import minimize


def _rhs(rho):
    def rhs(s, y, p):
        theta, m = y[0], y[1]
        fx, fy = p
        eps = rho * (fx * np.cos(theta) + fy * np.sin(theta))
        stretch = 1.0 + eps
        return np.vstack(
            [
                m,
                stretch * (fx * np.sin(theta) - fy * np.cos(theta)),
                stretch * np.cos(theta),
                stretch * np.sin(theta),
            ]
        )

    return rhs


def solve_elastica(x_end, y_end, guess, *, rho=0.0, tol=1e-8):
    """Solve the clamped-clamped elastica from an initial guess.

    Args:
        x_end: Guided-end x (L).
        y_end: Guided-end y (L).
        guess: ``(s, states (4, n), params (2,))`` or a previous result dict.
        rho: Axial compliance; 0 for inextensible.
        tol: solve_bvp tolerance.

    Returns:
        Dict with ``fx, fy`` (force on the link at the guided end), ``energy``,
        ``sol`` (callable of s giving the four states) and ``p`` (to seed the next solve),
        ``success``.
    """
    if isinstance(guess, dict):  # re-mesh: a mesh refined at one end position need not suit the next
        s = np.linspace(0.0, 1.0, 151)
        y, p = guess["sol"](s), guess["p"]
    else:
        s, y, p = guess

    def bc(ya, yb, p):
        return np.array([ya[0], ya[2], ya[3], yb[0], yb[2] - x_end, yb[3] - y_end])

    sol = solve_bvp(_rhs(rho), bc, s, y, p, tol=tol, max_nodes=100000)
    fx, fy = sol.p
    s_fine = np.linspace(0.0, 1.0, 4001)
    theta, m = sol.sol(s_fine)[:2]
    energy = 0.5 * simpson(m * m, x=s_fine)
    if rho > 0:
        eps = rho * (fx * np.cos(theta) + fy * np.sin(theta))
        energy += simpson(eps * eps, x=s_fine) / (2.0 * rho)
    return {"fx": fx, "fy": fy, "energy": energy, "success": sol.success, "sol": sol.sol, "p": sol.p}


def two_inflection_guess(x_end, y_end, amplitude=0.3, n=101):
    """Initial guess of the two-inflection (C-like) shape: a bump along the chord."""
    s = np.linspace(0.0, 1.0, n)
    chord_angle = np.arctan2(y_end, x_end)
    theta = chord_angle * (1.0 - np.cos(2 * np.pi * s)) + amplitude * np.sin(2 * np.pi * s)
    m = np.gradient(theta, s)
    x = np.cumsum(np.cos(theta)) / n
    y = np.cumsum(np.sin(theta)) / n
    force = -4.0 * np.pi**2 * np.array([np.cos(chord_angle), np.sin(chord_angle)])
    return s, np.vstack([theta, m, x, y]), force


def follow(targets, guess, *, rho=0.0):
    """Natural continuation of :func:`solve_elastica` over a sequence of end positions.

    Returns:
        List of result dicts, one per target.
    """
    out = []
    for x_end, y_end in targets:
        res = solve_elastica(x_end, y_end, guess, rho=rho)
        if not res["success"]:
            raise RuntimeError(f"solve_bvp failed at ({x_end}, {y_end})")
        out.append(res)
        guess = res
    return out


def minimise_rod(x_end, y_end, theta_start, *, segments=100):
    """Minimise the discretised bending energy of an inextensible clamped rod.

    ``segments`` straight pieces of angle ``theta_i``; curvature between neighbours over
    ``ds`` and between the clamps and the end pieces over ``ds/2``.

    Args:
        x_end: Guided-end x (L).
        y_end: Guided-end y (L).
        theta_start: Starting angles, callable of s or array (segments,).
        segments: Number of pieces.

    Returns:
        Dict with ``energy``, ``fx``, ``fy`` (from the Lagrange multipliers: force on the
        link at the guided end), ``theta``, ``success``.
    """
    ds = 1.0 / segments
    mids = (np.arange(segments) + 0.5) * ds
    start = theta_start(mids) if callable(theta_start) else np.asarray(theta_start, float)
    gaps = np.full(segments + 1, ds)
    gaps[0] = gaps[-1] = 0.5 * ds

    def energy(t):
        diff = np.diff(np.concatenate([[0.0], t, [0.0]]))
        return 0.5 * np.sum(diff * diff / gaps)

    def grad(t):
        q = np.diff(np.concatenate([[0.0], t, [0.0]])) / gaps
        return q[:-1] - q[1:]

    cons = [
        {"type": "eq", "fun": lambda t: ds * np.sum(np.cos(t)) - x_end, "jac": lambda t: -ds * np.sin(t)},
        {"type": "eq", "fun": lambda t: ds * np.sum(np.sin(t)) - y_end, "jac": lambda t: ds * np.cos(t)},
    ]
    res = minimize(
        energy, start, jac=grad, constraints=cons, method="SLSQP", options={"maxiter": 2000, "ftol": 1e-14}
    )
    t = res.x
    # Stationarity: grad U = F . d(end)/d(theta) = ds (-fx sin t + fy cos t): least squares.
    basis = ds * np.column_stack([-np.sin(t), np.cos(t)])
    (fx, fy), *_ = np.linalg.lstsq(basis, grad(t), rcond=None)
    return {"energy": energy(t), "fx": fx, "fy": fy, "theta": t, "success": res.success}


def mechanism_reference_force(params, d, *, axial_stretch=False):
    """F_M (N) of four links by :func:`follow`, continued outward from the two-inflection shape
    at d = h, in ``mechanism_force``'s convention: the force on each link at its guided end
    projected on the motion axis, times four, positive while the links resist motion toward a5.

    Args:
        params: A ``MechanismParams`` (geometry and material only are read).
        d: Displacements from a1, m, shape (n,).
        axial_stretch: The Reissner rod with the local strain (else inextensible).
    """
    import math

    h, th0, length = params.bias_m, params.as_cut_angle_rad, params.link_length_m
    rho = params.axial_compliance if axial_stretch else 0.0

    def end(value):
        return 1 - value / length * math.sin(th0), -value / length * math.cos(th0)

    start = follow([end(h)], two_inflection_guess(*end(h), amplitude=0.27), rho=rho)[0]
    up, down = d[d >= h], d[d < h][::-1]
    results = dict(zip(up, follow([end(v) for v in up], start, rho=rho), strict=True))
    results.update(zip(down, follow([end(v) for v in down], start, rho=rho), strict=True))
    fx, fy = np.array([[results[v]["fx"], results[v]["fy"]] for v in d]).T
    return -4.0 * params.force_unit_n * (fx * math.sin(th0) + fy * math.cos(th0))
