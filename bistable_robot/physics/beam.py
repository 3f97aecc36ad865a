"""One fixed-guided link by the elliptic-integral elastica (paper Eqs. 3-8).

The link is an inextensible Euler elastica of length ``L`` and bending stiffness ``EI``,
clamped at its fixed end (origin, tangent along +x) and at its guided end (tangent along
+x too: paper Eq. 8, ``theta1 = theta2 = 0``), the guided end placed at ``(x, y)``.
``P`` is the force applied *to the link* at the guided end, at angle ``psi`` from +x;
with it ``EI theta'' = P sin(theta - psi)`` and the paper's Eqs. 3-7 hold as printed.

Everything below is nondimensional unless a name says otherwise: lengths in ``L``,
forces in ``EI/L**2`` (so ``alpha = P L**2/EI``), moments and energies in ``EI/L``.

Branches. The amplitude ``phi`` runs from ``phi1`` to ``phi2`` with ``sin phi1 = sin phi2``
(Eq. 8); the inflection points are where ``phi`` crosses an odd multiple of ``pi/2``.
Two families cover every shape with up to three inflections:

* ``"C"``, the paper's second mode ``phi2 = phi1 + 2 pi``: one full period, two
  inflections, end moments equal. Over a full period the end displacement is parallel to
  the force, so the force is along the chord and ``alpha = (4 K(k))**2``: closed form.
  ``phi1 = arcsin(.)`` and ``phi1 = pi - arcsin(.)`` give two mirror shapes with the same
  force and energy; the first is returned.
* ``"S+"`` / ``"S-"``, point-symmetric shapes centred on ``phi = pi/2`` / ``3 pi/2``:
  ``phi1,2 = centre -/+ w``. ``w < pi`` is the paper's first mode (one inflection;
  ``"S+"`` is its ``phi2 = pi - phi1``, ``"S-"`` the same with ``phi1 = pi - arcsin(.)``,
  which is the one a guided end displaced toward -y needs). ``pi < w < 2 pi`` gives three
  inflections; ``w`` passes ``pi`` smoothly where the end moments change sign (the mode
  change). Unknowns ``(v, w)`` with ``k = 1/sqrt(1 + exp(2v))``: both ``k -> 0`` and
  ``k -> 1`` are then reached without rounding ``k`` (``kc = sqrt(1 - k**2)`` is kept).

Shapes with four or more inflections (two full periods, or ``w > 2 pi``) are not searched:
they are clamped-clamped modes above the third and never the stable, lowest-energy shape
along this stroke (checked against a direct energy minimisation in the tests). The
C family with ``k > 0.909`` (self-crossing figure-eight loops) is left out likewise.

Elliptic integrals use Carlson's forms (``scipy.special.elliprf``/``elliprd``) evaluated
from ``kc`` and from the amplitude measured from a quarter point, because
``ellipkinc(phi, m)`` takes ``m = k**2`` and cannot represent ``1 - m`` below 1e-16: near
the far end of the stroke the link is in tension with ``kc`` down to 1e-147 (the limit
kept here, see ``_V_MIN``).

Optional axial stretch (``rho = EI/(EA L**2) > 0``): the link is an inextensible elastica
of length ``L_e = L (1 + eps)`` and stiffness ``EI (1 + eps)`` (bending strain measured on
the unstretched length), ``eps = N/EA`` with ``N = F.r_B/L_e`` the mean axial force. This
is the minimiser over ``eps`` of ``U_bend + EA L eps**2/2``, so forces stay the gradient
of the energy; ``eps`` is explicit given ``(v, w)``, so the unknowns stay two.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from bistable_robot.util.checks import require_finite, require_positive
from bistable_robot.util.errors import NoSolutionError

#: (2 * 4.4934...)**2: second clamped-clamped buckling load, antisymmetric mode (EI/L**2).
SECOND_CLAMPED_BUCKLING_ALPHA = (2.0 * 4.493409457909064) ** 2
#: Margin below which an equilibrium counts as unstable (second-variation eigenvalue).
STABILITY_TOLERANCE = -1e-7
_SIGNS = {"S+": 1.0, "S-": -1.0}
_M_FIGURE_EIGHT = 0.826114765984970  # 2 E(m) = K(m): the C chord shrinks to zero here
_V_MIN = -340.0  # kc = exp(v) above 1e-148: kc**2 stays a normal double


@dataclass(frozen=True)
class LinkSolution:
    """One equilibrium of the link (nondimensional, see module docstring).

    Attributes:
        branch: ``"C"``, ``"S+"`` or ``"S-"``.
        k: Elliptic modulus of the (effective) elastica.
        kc: Complementary modulus ``sqrt(1 - k**2)``, kept for ``k -> 1``.
        psi: Direction of the end force, rad in ``(0, 2 pi]``.
        phi1: Amplitude at the fixed end, rad.
        phi2: Amplitude at the guided end, rad.
        alpha: ``P L_e**2 / EI_e`` of the effective elastica (``= P L**2/EI`` unstretched).
        stretch: Mean axial strain ``eps`` (0 for an inextensible link).
        force_x: Force on the link at the guided end, x component, ``EI/L**2``.
        force_y: Same, y component.
        energy: Strain energy (bending plus axial), ``EI/L``.
        x: Guided-end x reproduced by the solution, ``L``.
        y: Guided-end y reproduced by the solution, ``L``.
    """

    branch: str
    k: float
    kc: float
    psi: float
    phi1: float
    phi2: float
    alpha: float
    stretch: float
    force_x: float
    force_y: float
    energy: float
    x: float
    y: float

    @property
    def v(self) -> float:
        """Solver variable ``log(kc/k)``."""
        return math.log(self.kc) - math.log(self.k)

    @property
    def w(self) -> float:
        """Half-width ``(phi2 - phi1)/2`` of the amplitude interval, rad."""
        return 0.5 * (self.phi2 - self.phi1)

    @property
    def n_inflections(self) -> int:
        """Interior inflection points (odd multiples of pi/2 strictly inside (phi1, phi2))."""
        first = math.floor((self.phi1 - 0.5 * math.pi) / math.pi + 1e-12) + 1
        last = math.ceil((self.phi2 - 0.5 * math.pi) / math.pi - 1e-12) - 1
        return max(0, last - first + 1)

    @property
    def moment_fixed_end(self) -> float:
        """Bending moment ``EI theta'(0)`` at the fixed end (Eq. 7), ``EI/L``."""
        return 2.0 * self.k * math.sqrt(self.alpha) * math.cos(self.phi1)

    @property
    def moment_guided_end(self) -> float:
        """Bending moment ``EI theta'(L)`` at the guided end (Eq. 7), ``EI/L``."""
        return 2.0 * self.k * math.sqrt(self.alpha) * math.cos(self.phi2)

    @property
    def largest_moment(self) -> float:
        """Largest ``|EI theta'|`` along the link, ``EI/L``: ``2 k sqrt(alpha) max |cos phi|``
        over the amplitude's interval ``[phi1, phi2]`` (Eq. 7 at every arc length, since
        ``phi`` runs monotonically from one end to the other). Where the interval holds a
        multiple of pi (an interior curvature peak) that is ``2 k sqrt(alpha)``; else the
        larger end moment."""
        peak = math.floor(self.phi2 / math.pi) * math.pi >= self.phi1
        cosine = 1.0 if peak else max(abs(math.cos(self.phi1)), abs(math.cos(self.phi2)))
        return 2.0 * self.k * math.sqrt(self.alpha) * cosine


@dataclass(frozen=True)
class LinkState:
    """A link equilibrium in SI units (see :func:`solve_link`).

    Attributes:
        force_x_n: Force applied to the link at the guided end, x (along the as-cut
            link), N.
        force_y_n: Same, y, N.
        moment_fixed_n_m: Bending moment at the fixed end, N m.
        moment_guided_n_m: Bending moment at the guided end, N m.
        energy_j: Strain energy, J.
        stability_margin: Lowest second-variation eigenvalue (nondimensional, > 0 stable).
        solution: The nondimensional solution it came from.
    """

    force_x_n: float
    force_y_n: float
    moment_fixed_n_m: float
    moment_guided_n_m: float
    energy_j: float
    stability_margin: float
    solution: LinkSolution


# The same formulas run on floats (math) inside the root finders, where numpy's per-call
# overhead would cost 5x, and on arrays (numpy) for the multistart grid and the shapes.
_SCALAR = SimpleNamespace(
    sin=math.sin, cos=math.cos, hypot=math.hypot, atan2=math.atan2, exp=math.exp, sqrt=math.sqrt,
    rint=round, fabs=abs, maximum=max, where=lambda c, a, b: a if c else b,
)  # fmt: skip
_ARRAY = SimpleNamespace(
    sin=np.sin, cos=np.cos, hypot=np.hypot, atan2=np.arctan2, exp=np.exp, sqrt=np.sqrt,
    rint=np.round, fabs=np.abs, maximum=np.maximum, where=np.where,
)  # fmt: skip


def _ops(*values) -> SimpleNamespace:
    return _SCALAR if all(isinstance(value, float | int) for value in values) else _ARRAY


def _moduli(v, ops=_ARRAY):
    """``k = 1/sqrt(1 + e^{2v})`` and ``kc = 1/sqrt(1 + e^{-2v})`` without overflow."""
    small = ops.exp(-ops.fabs(v))
    big = 1.0 / ops.sqrt(1.0 + small * small)
    return ops.where(v > 0, small * big, big), ops.where(v > 0, big, small * big)


@functools.cache
def _carlson():
    """scipy.special's ``(elliprf, elliprd)``, imported on the first call: a process that finds
    its tables in the disk cache never imports scipy.special. A function-level import in the
    callers below would cost a microsecond on each of their thousands of calls per table."""
    from scipy.special import elliprd, elliprf

    return elliprf, elliprd


def _complete(k, kc):
    """Complete integrals ``K(k), E(k)`` from Carlson's forms (accurate as ``kc -> 0``)."""
    elliprf, elliprd = _carlson()
    rf = elliprf(0.0, kc * kc, 1.0)
    return rf, rf - k * k / 3.0 * elliprd(0.0, kc * kc, 1.0)


def _quarter_integrals(eps, k, kc, ops=None):
    """F and E measured from a quarter point of the amplitude.

    Returns ``G = F(c + eps) - F(c)`` and ``H = E(c + eps) - E(c)`` for ``c`` an odd
    multiple of pi/2, i.e. integrals of ``1/D`` and ``D`` with
    ``D(t) = sqrt(sin(t)**2 + kc**2 cos(t)**2)``. Jacobi's complementary amplitude
    ``tan(chi) = tan(eps)/kc`` turns them into ``F(chi)`` and ``E(chi) - k**2 cos(eps)
    sin(chi)`` with every Carlson argument formed without cancellation.
    """
    elliprf, elliprd = _carlson()
    ops = ops or _ops(eps, k, kc)
    n = ops.rint(eps / math.pi)
    r = eps - n * math.pi
    sin_r, cos_r = ops.sin(r), ops.cos(r)
    d = ops.hypot(sin_r, kc * cos_r)
    s_chi = sin_r / d
    c_chi = kc * cos_r / d
    d_chi2 = c_chi * c_chi + kc * kc * s_chi * s_chi
    rf = elliprf(c_chi * c_chi, d_chi2, 1.0)
    rd = elliprd(c_chi * c_chi, d_chi2, 1.0)
    big_k, big_e = (0.0, 0.0) if ops is _SCALAR and n == 0 else _complete(k, kc)
    g = s_chi * rf + 2.0 * n * big_k
    h = s_chi * rf - k * k / 3.0 * s_chi**3 * rd - k * k * cos_r * s_chi + 2.0 * n * big_e
    return g, h


def _quarter_f(eps, k, kc, ops=None):
    """``G`` of :func:`_quarter_integrals` alone (same operations: no ``elliprd`` and no
    ``E``), for the inversions that need only the arc length."""
    elliprf = _carlson()[0]
    ops = ops or _ops(eps, k, kc)
    n = ops.rint(eps / math.pi)
    r = eps - n * math.pi
    sin_r, cos_r = ops.sin(r), ops.cos(r)
    d = ops.hypot(sin_r, kc * cos_r)
    s_chi = sin_r / d
    c_chi = kc * cos_r / d
    d_chi2 = c_chi * c_chi + kc * kc * s_chi * s_chi
    big_k = 0.0 if ops is _SCALAR and n == 0 else elliprf(0.0, kc * kc, 1.0)
    return s_chi * elliprf(c_chi * c_chi, d_chi2, 1.0) + 2.0 * n * big_k


def _stretch(q, ops=_ARRAY):
    """Root of ``eps (1 + eps) = q`` near 0, written to avoid cancellation."""
    return 2.0 * q / (1.0 + ops.sqrt(ops.maximum(1.0 + 4.0 * q, 1e-300)))


def point_symmetric_end(v, w, sign: float, rho: float = 0.0) -> dict:
    """Guided end and loads of the point-symmetric family (paper Eqs. 3-5, vectorised).

    Args:
        v: ``log(kc/k)``, any real (float or array).
        w: Half-width of the amplitude interval, rad in ``(0, 2 pi)`` (float or array).
        sign: ``sin(centre)``: +1 for ``"S+"``, -1 for ``"S-"``.
        rho: Axial compliance ``EI/(EA L**2)``; 0 for an inextensible link.

    Returns:
        Dict of floats or arrays: ``x, y`` (guided end, ``L``), ``alpha``, ``psi`` (rad),
        ``k``, ``kc``, ``stretch``, ``energy`` (``EI/L``), ``phi1``, ``phi2`` (rad).
    """
    ops = _ops(v, w)
    if ops is _ARRAY:
        v, w = np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    k, kc = _moduli(ops.maximum(v, _V_MIN), ops)
    g, h = _quarter_integrals(w, k, kc, ops)
    d_f, d_e = 2.0 * g, 2.0 * h  # Eq. 3: sqrt(alpha) = F(phi2) - F(phi1)
    sw, cw = ops.sin(w), ops.cos(w)
    # Eq. 8: k sin(phi1) = cos(psi/2) with sin(phi1) = sign cos(w); sin(psi/2) = D(phi1).
    psi = 2.0 * ops.atan2(ops.hypot(sw, kc * cw), sign * k * cw)
    sin_psi, cos_psi = ops.sin(psi), ops.cos(psi)
    q = 2.0 * d_e - d_f
    # Eqs. 4-5 with cos(phi2) - cos(phi1) = -2 sign sin(w).
    x = -(-4.0 * k * sign * sin_psi * sw + cos_psi * q) / d_f
    y = -(4.0 * k * sign * cos_psi * sw + sin_psi * q) / d_f
    alpha = d_f * d_f
    eps = _stretch(rho * alpha * (x * cos_psi + y * sin_psi), ops)
    energy = 2.0 * d_f * (d_e - kc * kc * d_f)
    if rho > 0.0:
        energy = energy + eps * eps / (2.0 * rho)
    centre = 0.5 * math.pi * (2.0 - sign)
    return {
        "x": (1.0 + eps) * x,
        "y": (1.0 + eps) * y,
        "alpha": alpha,
        "psi": psi,
        "k": k,
        "kc": kc,
        "stretch": eps,
        "energy": energy,
        "phi1": centre - w,
        "phi2": centre + w,
    }


def _end_xy(v: float, w: float, sign: float, rho: float) -> tuple[float, float]:
    """``x, y`` of :func:`point_symmetric_end` on floats, and nothing else.

    The root finders' hot path: the same operations in the same order (so the same
    roundoff), without the array dispatch, the other outputs, and the complete integrals
    that only a half-width past ``pi/2`` needs.
    """
    elliprf, elliprd = _carlson()
    small = math.exp(-abs(max(v, _V_MIN)))
    big = 1.0 / math.sqrt(1.0 + small * small)
    k, kc = (small * big, big) if v > 0 else (big, small * big)
    n = round(w / math.pi)
    r = w - n * math.pi
    sin_r, cos_r = math.sin(r), math.cos(r)
    d = math.hypot(sin_r, kc * cos_r)
    s_chi = sin_r / d
    c_chi = kc * cos_r / d
    d_chi2 = c_chi * c_chi + kc * kc * s_chi * s_chi
    rf = elliprf(c_chi * c_chi, d_chi2, 1.0)
    rd = elliprd(c_chi * c_chi, d_chi2, 1.0)
    big_k, big_e = _complete(k, kc) if n else (0.0, 0.0)
    g = s_chi * rf + 2.0 * n * big_k
    h = s_chi * rf - k * k / 3.0 * s_chi**3 * rd - k * k * cos_r * s_chi + 2.0 * n * big_e
    d_f, d_e = 2.0 * g, 2.0 * h
    sw, cw = math.sin(w), math.cos(w)
    psi = 2.0 * math.atan2(math.hypot(sw, kc * cw), sign * k * cw)
    sin_psi, cos_psi = math.sin(psi), math.cos(psi)
    q = 2.0 * d_e - d_f
    x = -(-4.0 * k * sign * sin_psi * sw + cos_psi * q) / d_f
    y = -(4.0 * k * sign * cos_psi * sw + sin_psi * q) / d_f
    alpha = d_f * d_f
    q = rho * alpha * (x * cos_psi + y * sin_psi)
    eps = 2.0 * q / (1.0 + math.sqrt(max(1.0 + 4.0 * q, 1e-300)))
    return (1.0 + eps) * x, (1.0 + eps) * y


def _solution(branch, out) -> LinkSolution:
    eps = float(out["stretch"])
    force = float(out["alpha"]) / (1.0 + eps)  # P = alpha EI_e/L_e**2, in EI/L**2
    return LinkSolution(
        branch=branch,
        k=float(out["k"]),
        kc=float(out["kc"]),
        psi=float(out["psi"]),
        phi1=float(out["phi1"]),
        phi2=float(out["phi2"]),
        alpha=float(out["alpha"]),
        stretch=eps,
        force_x=force * math.cos(float(out["psi"])),
        force_y=force * math.sin(float(out["psi"])),
        energy=float(out["energy"]),
        x=float(out["x"]),
        y=float(out["y"]),
    )


def two_inflection_solution(x: float, y: float, rho: float = 0.0) -> LinkSolution | None:
    """The paper's second mode (``phi2 = phi1 + 2 pi``) in closed form, if it exists.

    The force is along the chord, ``alpha = (4K)**2`` and the chord is ``2E/K - 1`` of the
    (effective) length; ``m = k**2`` is found by ``brentq``. The shape exists while the end
    tangents lie within the swing of the tangent, ``k >= |cos(psi/2)|``; at equality it
    merges with the point-symmetric family at ``w = pi`` (a pitchfork).

    Args:
        x: Guided-end x, ``L``.
        y: Guided-end y, ``L``.
        rho: Axial compliance ``EI/(EA L**2)``.

    Returns:
        The solution, or None where this branch has no shape.
    """
    from scipy.optimize import brentq

    elliprf, elliprd = _carlson()
    chord = math.hypot(x, y)
    # 1 - chord without cancellation, so that tiny displacements keep their digits.
    deficit = ((1.0 - x) * (1.0 + x) - y * y) / (1.0 + chord)

    def mismatch(m):
        kc = math.sqrt(1.0 - m)
        rf, rd = elliprf(0.0, kc * kc, 1.0), elliprd(0.0, kc * kc, 1.0)
        shrink = 2.0 * m / 3.0 * rd / rf  # 1 - (2E/K - 1) = 2(K - E)/K
        eps = float(_stretch(-16.0 * rho * rf * rf * (1.0 - shrink))) if rho > 0 else 0.0
        return deficit - shrink + eps * (1.0 - shrink)  # (1 + eps)(2E/K - 1) - chord

    if chord == 0.0 or mismatch(0.0) <= 0.0:
        return None
    scale = max(deficit, 1e-300)
    m = brentq(mismatch, 0.0, _M_FIGURE_EIGHT, xtol=1e-15 * scale, rtol=1e-15, maxiter=200)
    k, kc = math.sqrt(m), math.sqrt(1.0 - m)
    big_k, big_e = _complete(k, kc)
    psi = math.atan2(y, x) + math.pi
    cos_half = math.cos(0.5 * psi)
    if abs(cos_half) > k * (1.0 + 1e-12):
        return None
    phi1 = math.asin(max(-1.0, min(1.0, cos_half / k)))
    alpha = 16.0 * big_k * big_k
    ratio = 2.0 * big_e / big_k - 1.0
    eps = float(_stretch(-rho * alpha * ratio)) if rho > 0 else 0.0
    energy = 32.0 * big_k * (big_e - kc * kc * big_k) + (eps * eps / (2.0 * rho) if rho > 0 else 0.0)
    out = {
        "x": -(1.0 + eps) * ratio * math.cos(psi),
        "y": -(1.0 + eps) * ratio * math.sin(psi),
        "alpha": alpha,
        "psi": psi,
        "k": k,
        "kc": kc,
        "stretch": eps,
        "energy": energy,
        "phi1": phi1,
        "phi2": phi1 + 2.0 * math.pi,
    }
    return _solution("C", out)


def _residual(z, x, y, sign, rho):
    end_x, end_y = _end_xy(float(z[0]), float(z[1]), sign, rho)
    return np.array([end_x - x, end_y - y])


def _jacobian_terms(v: float, w: float, sign: float, rho: float) -> tuple[float, float, float, float]:
    """Central-difference Jacobian ``d(x, y)/d(v, w)`` from four scalar evaluations.

    Accurate to ~1e-10 instead of the ~1e-8 of forward differences, which matters for
    nearly straight links where the axial force shows only in the second-order
    shortening; four float evaluations cost less than one vectorised one of four points.
    """
    sv, sw = 1e-6 * max(abs(v), 1e-3), 1e-6 * max(abs(w), 1e-3)
    ax, ay = _end_xy(v + sv, w, sign, rho)
    bx, by = _end_xy(v - sv, w, sign, rho)
    cx, cy = _end_xy(v, w + sw, sign, rho)
    dx, dy = _end_xy(v, w - sw, sign, rho)
    return (ax - bx) / (2.0 * sv), (cx - dx) / (2.0 * sw), (ay - by) / (2.0 * sv), (cy - dy) / (2.0 * sw)


def _jacobian(z, x, y, sign, rho):
    """:func:`_jacobian_terms` as the 2x2 array MINPACK wants."""
    jxv, jxw, jyv, jyw = _jacobian_terms(float(z[0]), float(z[1]), sign, rho)
    return np.array([[jxv, jxw], [jyv, jyw]])


def _newton(z0, x, y, sign, rho, tolerance, max_iter=40):
    """Newton on floats from a nearby start (a continuation seed); None if it fails.

    The Jacobian is kept while each step cuts the misfit at least tenfold (a chord step
    costs one evaluation, a new Jacobian four). Runs until the misfit is within
    ``tolerance`` and stops improving (roundoff), so it ends at least as close as
    MINPACK's ``xtol = 1e-13``; gives up on leaving the branch's domain or on two growing
    steps in a row, leaving the start to the robust solvers.
    """
    v, w = float(z0[0]), float(z0[1])
    end_x, end_y = _end_xy(v, w, sign, rho)
    misfit = max(abs(end_x - x), abs(end_y - y))
    jacobian, growing = None, 0
    for _ in range(max_iter):
        if not math.isfinite(misfit):
            return None
        if jacobian is None:
            jxv, jxw, jyv, jyw = jacobian = _jacobian_terms(v, w, sign, rho)
            det = jxv * jyw - jxw * jyv
            if det == 0.0 or not math.isfinite(det):
                return None
        rx, ry = end_x - x, end_y - y
        v, w = v - (jyw * rx - jxw * ry) / det, w - (jxv * ry - jyv * rx) / det
        if not (0.0 < w < 2.0 * math.pi and v >= _V_MIN and math.isfinite(v)):
            return None
        end_x, end_y = _end_xy(v, w, sign, rho)
        previous, misfit = misfit, max(abs(end_x - x), abs(end_y - y))
        if misfit <= tolerance and misfit >= 0.1 * previous:
            return v, w
        if misfit > 0.1 * previous:
            jacobian = None  # slow (or no) progress: refresh the Jacobian
        growing = growing + 1 if misfit > previous else 0
        if growing >= 2:
            return None
    return (v, w) if misfit <= tolerance else None


def _tolerance(x: float, y: float) -> float:
    """Accepted end misfit: relative to the deflection, so nearly straight links are solved
    as accurately."""
    return 1e-15 + 1e-9 * math.hypot(1.0 - x, y)


def _accept(z, x, y, sign, rho, branch) -> LinkSolution | None:
    if not (np.all(np.isfinite(z)) and 0.0 < z[1] < 2.0 * np.pi and z[0] >= _V_MIN):
        return None
    if np.max(np.abs(_residual(z, x, y, sign, rho))) > _tolerance(x, y):
        return None
    return _solution(branch, point_symmetric_end(z[0], z[1], sign, rho))


def point_symmetric_solution(
    x: float, y: float, branch: str, guess: tuple[float, float], rho: float = 0.0, *, fallback: bool = True
) -> LinkSolution | None:
    """Solve the point-symmetric family for ``(v, w)`` from a starting guess.

    With ``fallback`` (a continuation seed, close to the root) a plain Newton iteration on
    floats first (:func:`_newton`); then MINPACK's hybrid Newton (``scipy.optimize.root``);
    if that fails or leaves the branch too, a bounded trust-region least-squares from the
    same guess. Multistart seeds (no fallback) get MINPACK alone, on a short budget.

    Args:
        x: Guided-end x, ``L``.
        y: Guided-end y, ``L``.
        branch: ``"S+"`` or ``"S-"``.
        guess: Starting ``(v, w)``.
        rho: Axial compliance ``EI/(EA L**2)``.
        fallback: Try least squares when Newton fails.

    Returns:
        The solution, or None if neither iteration converged.
    """
    from scipy.optimize import least_squares, root

    sign = _SIGNS[branch]
    z0 = np.array(guess, dtype=float)
    with np.errstate(all="ignore"):
        if fallback:  # a continuation seed: plain Newton nearly always converges, and sooner
            z = _newton(z0, x, y, sign, rho, _tolerance(x, y))
            found = None if z is None else _accept(np.array(z), x, y, sign, rho, branch)
            if found is not None:
                return found
        args = (x, y, sign, rho)
        # Multistart seeds (no fallback) get a short budget: good ones converge in ~10 steps.
        options = {"xtol": 1e-13} if fallback else {"xtol": 1e-13, "maxfev": 40}
        sol = root(_residual, z0, args=args, jac=_jacobian, method="hybr", options=options)
        found = _accept(sol.x, x, y, sign, rho, branch)
        if found is None and fallback:
            lsq = least_squares(
                _residual,
                np.clip(z0, [_V_MIN, 1e-9], [60.0, 2.0 * np.pi - 1e-9]),
                args=(x, y, sign, rho),
                bounds=([_V_MIN, 0.0], [60.0, 2.0 * np.pi]),
                xtol=1e-15,
                ftol=1e-15,
                gtol=1e-15,
            )
            found = _accept(lsq.x, x, y, sign, rho, branch)
    return found


def seed_from_loads(fx: float, fy: float, m1: float, branch: str) -> tuple[float, float] | None:
    """``(v, w)`` of the point-symmetric shape with end force ``(fx, fy)`` and fixed-end moment ``m1``.

    Inverts Eqs. 6-8: ``k**2 = cos(psi/2)**2 + (m1 / (2 sqrt(alpha)))**2`` and
    ``cos(psi/2) = sign k cos(w)``, ``m1 = 2 k sqrt(alpha) sign sin(w)``.

    Returns:
        The pair, or None if those loads need ``k >= 1`` (no inflection).
    """
    alpha = math.hypot(fx, fy)
    if alpha == 0.0:
        return None
    psi = math.atan2(fy, fx) % (2.0 * math.pi)
    k = math.hypot(math.cos(0.5 * psi), m1 / (2.0 * math.sqrt(alpha)))
    if not 0.0 < k < 1.0:
        return None
    sign = _SIGNS[branch]
    w = math.atan2(sign * m1 / (2.0 * math.sqrt(alpha)), sign * math.cos(0.5 * psi)) % (2.0 * math.pi)
    return math.log(math.sqrt(1.0 - k * k) / k), w


def _beam_column(n: float, delta: float) -> tuple[float, float]:
    """Fixed-end moment and end shortening of a linear fixed-guided beam-column.

    Unit length and ``EI``, axial load ``n`` (tension > 0), end offset ``delta``: the
    deflection solves ``w'''' = n w''``, so the moment is ``delta n tau / (2 (1 - tau))``
    with ``tau = tanh(mu/2)/(mu/2)``, ``mu = sqrt(n)`` (``tan`` in compression), and the
    shortening ``int w'**2/2`` follows in closed form. Below ``|n| = 1e-3``, where that
    cancels, the series ``6 delta (1 + n/60)`` and ``delta**2 (0.6 - n/700)``.
    """
    if abs(n) < 1e-3:
        return 6.0 * delta * (1.0 + n / 60.0), delta * delta * (0.6 - n / 700.0)
    if n > 0.0:
        half = 0.5 * math.sqrt(n)
        tau = math.tanh(half) / half
        a = 1.0 - tau
        return delta * n * tau / (2.0 * a), 0.5 * delta * delta * (1.5 / a - n * tau * tau / (8.0 * a * a))
    half = 0.5 * math.sqrt(-n)
    s, c = math.sin(half), math.cos(half)
    g = half * c - s  # sin/cos form: finite where tan is not; zero at the antisymmetric load
    moment = delta * n * s / (2.0 * g)
    return moment, 0.5 * delta * delta * (1.5 * half * c / g + half * half * s * s / (2.0 * g * g))


def _beam_column_force(x: float, y: float, rho: float) -> tuple[float, float] | None:
    """``(alpha, psi)`` of the linear beam-column whose (stretched) end sits at ``(x, y)``.

    The axial load ``n`` solves ``(1 + eps) (1 - shortening(n)) = x`` with the offset
    ``y / (1 + eps)`` and ``eps`` the surrogate's stretch; the transverse force follows
    from the moment balance ``m1 = (fy x - n y)/2`` of a point-symmetric shape. The
    residual rises monotonically from the antisymmetric clamped buckling load (where the
    shortening diverges) to infinite tension, so the root is unique when bracketed.

    Returns:
        The pair, or None if no axial load in that range reaches ``x``.
    """
    from scipy.optimize import brentq

    def state(n):
        eps = rho * n
        for _ in range(3):  # eps is small: a few fixed-point passes settle it
            delta = y / (1.0 + eps)
            moment, shortening = _beam_column(n, delta)
            x_e = 1.0 - shortening
            fy = (2.0 * moment + n * delta) / x_e
            eps = _stretch(rho * (n * x_e + fy * delta), _SCALAR)
        return (1.0 + eps) * x_e - x, fy

    low, high = -SECOND_CLAMPED_BUCKLING_ALPHA * (1.0 - 1e-9), 1.0
    if not state(low)[0] < 0.0:
        return None
    while state(high)[0] <= 0.0:
        high *= 4.0
        if high > 1e12:
            return None
    n = brentq(lambda t: state(t)[0], low, high, xtol=1e-12, rtol=1e-12)
    fy = state(n)[1]
    return math.hypot(n, fy), math.atan2(fy, n) % (2.0 * math.pi)


def _seeds_from_force(alpha: float, psi: float, branch: str) -> list[tuple[float, float]]:
    """Every ``(v, w)`` of one point-symmetric branch whose end force is ``(alpha, psi)``.

    Eq. 8 gives ``cos(w) = sign cos(psi/2)/k``, i.e. ``sin(w) = sqrt(sin(psi/2)**2 -
    kc**2)/k`` (no cancellation as ``k -> 1``), for ``w`` below or above ``pi``; Eq. 3,
    ``sqrt(alpha) = 2 G(w)``, is then one equation in ``v``, bracketed on a grid from
    ``_V_MIN`` up to the edge ``kc = sin(psi/2)`` (where ``w`` is 0 or ``pi``) and solved
    by ``brentq``. Unlike :func:`seed_from_loads` it needs no end moment, whose estimate
    cancels in ``kc**2`` for a link under strong tension (where ``v ~ -sqrt(alpha)/2``).
    """
    from scipy.optimize import brentq

    c = _SIGNS[branch] * math.cos(0.5 * psi)
    s2 = math.sin(0.5 * psi) ** 2
    root_alpha = math.sqrt(alpha)
    half_s, half_c = math.sqrt(s2), abs(c)
    v_edge = 60.0 if half_c == 0.0 or half_s == 0.0 else min(60.0, math.log(half_s) - math.log(half_c))
    if v_edge <= _V_MIN:
        return []

    def width(v, upper, ops):
        k, kc = _moduli(v, ops)
        w = ops.atan2(ops.sqrt(ops.maximum(s2 - kc * kc, 0.0)), c)
        return (2.0 * math.pi - w if upper else w), k, kc

    def mismatch(v, upper):
        w, k, kc = width(v, upper, _SCALAR)
        return 2.0 * _quarter_f(w, k, kc, _SCALAR) - root_alpha

    # Coarse in deep tension, where 2 G is nearly linear in v (log(2 tan(w)/kc)).
    grid = np.concatenate(
        [np.arange(_V_MIN, min(v_edge, -40.0), 4.0), np.arange(-40.0, v_edge, 0.5), [v_edge]]
    )
    seeds = []
    for upper in (False, True):
        w, k, kc = width(grid, upper, _ARRAY)
        r = 2.0 * _quarter_f(w, k, kc, _ARRAY) - root_alpha
        for i in np.flatnonzero(r[:-1] * r[1:] < 0.0):
            v = brentq(mismatch, grid[i], grid[i + 1], args=(upper,), xtol=1e-13)
            seeds.append((v, float(width(v, upper, _SCALAR)[0])))
    return seeds


def search_point_symmetric(x: float, y: float, branch: str, rho: float = 0.0) -> list[LinkSolution]:
    """Multistart fallback: every solution of one point-symmetric branch it can find.

    Starts: the local minima of the residual on a grid over ``v`` in [-24, 10] (``k``
    from 4.5e-5 to 1 - 1e-21) and ``w`` in [1e-5, 2 pi), and, because the residual of a
    nearly straight link is too flat for a grid to bracket, the loads of linear
    fixed-guided theory (``fy = 12 y``, ``m1 = 6 y``) under a range of axial loads, and the
    end force of the linear beam-column that reaches ``(x, y)`` (:func:`_beam_column_force`,
    inverted by :func:`_seeds_from_force`). The last one is what finds a stretched link in
    tension: its ``v ~ -sqrt(alpha)/2`` lies far below the grid once ``alpha`` is in the
    thousands (thin links, ``rho ~ 1e-6``). Each is polished by
    :func:`point_symmetric_solution`.

    Returns:
        Distinct solutions found (possibly none).
    """
    sign = _SIGNS[branch]
    # w runs geometrically down to 1e-5: nearly straight links (small loads) live there.
    w_grid = np.concatenate([np.geomspace(1e-5, 0.01, 8), np.linspace(0.02, 2 * np.pi - 0.02, 64)])
    v, w = np.meshgrid(np.linspace(-24.0, 10.0, 35), w_grid, indexing="ij")
    with np.errstate(all="ignore"):
        out = point_symmetric_end(v, w, sign, rho)
    r = np.hypot(out["x"] - x, out["y"] - y)
    r[~np.isfinite(r)] = np.inf
    padded = np.pad(r, 1, constant_values=np.inf)
    neighbours = np.stack(
        [
            padded[1 + i : padded.shape[0] - 1 + i, 1 + j : padded.shape[1] - 1 + j]
            for i in (-1, 0, 1)
            for j in (-1, 0, 1)
        ]
    )
    minima = np.argwhere((r <= neighbours.min(axis=0)) & np.isfinite(r))
    starts = [(v[i, j], w[i, j]) for i, j in minima[np.argsort(r[minima[:, 0], minima[:, 1]])][:6]]
    loads = _beam_column_force(x, y, rho)
    if loads is not None:
        starts.extend(_seeds_from_force(*loads, branch))
    if math.hypot(1.0 - x, y) < 0.05:
        fy = 12.0 * y
        axial = [r * abs(fy) for r in (-3.0, -1.0, -0.3, -0.1, 0.0, 0.1, 0.3, 1.0, 3.0)]
        for fx in [*axial, -70.0, -40.0, -20.0, -5.0, 5.0, 20.0, 60.0]:
            seed = seed_from_loads(fx, fy, 0.5 * fy, branch)
            if seed is not None:
                starts.append(seed)
    found: list[LinkSolution] = []
    for start in starts:
        sol = point_symmetric_solution(x, y, branch, start, rho, fallback=False)
        if sol is not None and not any(_same(sol, other) for other in found):
            found.append(sol)
    return found


def _same(a: LinkSolution, b: LinkSolution) -> bool:
    return a.branch == b.branch and abs(a.v - b.v) < 1e-6 and abs(a.w - b.w) < 1e-6


def link_equilibria(
    x: float, y: float, *, rho: float = 0.0, seeds: tuple[LinkSolution, ...] = (), search: bool = True
) -> list[LinkSolution]:
    """Equilibria of the link with its guided end at ``(x, y)``.

    The two-inflection shape in closed form; the point-symmetric ones continued from
    ``seeds`` (solutions at a nearby end position) and, if ``search`` or if a seed's
    branch could not be continued, from the multistart grid.

    Args:
        x: Guided-end x, ``L``.
        y: Guided-end y, ``L``.
        rho: Axial compliance ``EI/(EA L**2)``.
        seeds: Earlier solutions to continue.
        search: Run the multistart grid for both point-symmetric branches.

    Returns:
        Distinct equilibria, unsorted.
    """
    found: list[LinkSolution] = []
    two = two_inflection_solution(x, y, rho)
    if two is not None:
        found.append(two)
    for branch in _SIGNS:
        lost = False
        for seed in (s for s in seeds if s.branch == branch):
            sol = point_symmetric_solution(x, y, branch, (seed.v, seed.w), rho)
            if sol is None:
                lost = True
            elif not any(_same(sol, other) for other in found):
                found.append(sol)
        if search or lost:
            found.extend(
                s for s in search_point_symmetric(x, y, branch, rho) if not any(_same(s, o) for o in found)
            )
    return found


def _shape_terms(sol: LinkSolution, s: np.ndarray):
    """``k sin(phi(s))`` and ``D(phi(s))`` at arc lengths ``s`` (in ``L_e``)."""
    from scipy.special import ellipj, ellipkinc

    root_alpha = math.sqrt(sol.alpha)
    if sol.branch == "C":
        m = sol.k * sol.k  # C never reaches k -> 1 (k < 0.909), so ellipj is accurate
        phi = ellipj(ellipkinc(sol.phi1, m) + root_alpha * s, m)[3]
        return sol.k * np.sin(phi), np.sqrt(1.0 - m * np.sin(phi) ** 2)
    k, kc = sol.k, sol.kc
    eps = _centred_offset(root_alpha * (s - 0.5), sol.w, k, kc)
    return k * _SIGNS[sol.branch] * np.cos(eps), np.hypot(np.sin(eps), kc * np.cos(eps))


def _centred_offset(target, w, k, kc):
    """Amplitude offset ``eps`` in [-w, w] from the centre with ``G(eps) = target``.

    ``G`` is odd and increasing with ``dG/deps = 1/D``, node by node. For ``w < pi/2`` Newton
    runs on ``z = asinh(tan(eps)/kc)``, where ``dG/dz = cos(eps)`` lies in [cos w, 1]: G is
    concave in z and the start ``z = |target|`` lies left of the root, so it converges
    monotonically even in the tension boundary layers (``kc -> 0``). Wider intervals (k well
    below 1) use a bracketed Newton on ``eps`` seeded by ``ellipj``, which itself rounds
    ``m`` to 1 for ``kc < 1e-8`` and returns NaN for large arguments.
    """
    from scipy.special import ellipj

    t = np.abs(target)
    if w < 0.5 * np.pi - 0.01:
        z_max = np.arcsinh(np.tan(w) / kc)
        z = np.minimum(t, z_max)
        for _ in range(100):
            tan_eps = np.where(z < 30.0, kc * np.sinh(z), 0.5 * np.exp(np.minimum(z + np.log(kc), 700.0)))
            eps = np.arctan(tan_eps)
            f = _quarter_f(eps, k, kc) - t
            if np.all(np.abs(f) <= 1e-13 * np.maximum(1.0, t)):
                break
            z = np.minimum(z - f / np.cos(eps), z_max)
        return np.sign(target) * eps
    chi = ellipj(t, k * k)[3]
    eps = chi + np.arctan((kc - 1.0) * np.sin(chi) * np.cos(chi) / (np.cos(chi) ** 2 + kc * np.sin(chi) ** 2))
    lo, hi = np.zeros_like(t), np.full_like(t, w)
    eps = np.where(np.isfinite(eps), np.clip(eps, 0.0, w), 0.5 * w)
    for _ in range(200):
        f = _quarter_f(eps, k, kc) - t
        if np.all((np.abs(f) <= 1e-13 * np.maximum(1.0, t)) | (hi - lo <= 1e-15)):
            break
        lo, hi = np.where(f < 0.0, eps, lo), np.where(f < 0.0, hi, eps)
        newton = eps - f * np.hypot(np.sin(eps), kc * np.cos(eps))
        eps = np.where((newton >= lo) & (newton <= hi), newton, 0.5 * (lo + hi))
    return np.sign(target) * eps


def link_shape(sol: LinkSolution, n: int = 201) -> dict[str, np.ndarray]:
    """Tangent angle and centreline of the (effective) elastica.

    Args:
        sol: A solution.
        n: Number of points.

    Returns:
        Dict with ``s``, ``theta`` (rad), ``x``, ``y`` (all lengths in ``L_e``).
    """
    from scipy.integrate import cumulative_trapezoid

    s = np.linspace(0.0, 1.0, n)
    ks, d = _shape_terms(sol, s)
    theta = sol.psi - 2.0 * np.arctan2(d, ks)
    theta = theta - 2.0 * np.pi * np.round(theta[0] / (2.0 * np.pi))
    return {
        "s": s,
        "theta": theta,
        "x": cumulative_trapezoid(np.cos(theta), s, initial=0.0),
        "y": cumulative_trapezoid(np.sin(theta), s, initial=0.0),
    }


@functools.lru_cache(maxsize=64)
def _gauss_nodes(panels: int) -> tuple[np.ndarray, np.ndarray]:
    """Composite 32-point Gauss-Legendre rule on [0, 1] with ``panels`` equal panels.

    Composite, because one high-order rule for the thin boundary layers of a link in strong
    tension would need thousands of nodes, and ``leggauss`` costs O(n**2) to build.
    """
    t, w = np.polynomial.legendre.leggauss(32)
    left = np.arange(panels)[:, None] / panels
    return (left + 0.5 * (t + 1.0) / panels).ravel(), np.tile(0.5 * w / panels, panels)


@functools.lru_cache(maxsize=64)
def _sine_basis(panels: int, modes: int) -> tuple[np.ndarray, np.ndarray]:
    """``sin(j pi s)`` at the nodes of :func:`_gauss_nodes` and the diagonal ``(j pi)**2/2``."""
    j = np.arange(1, modes + 1)
    basis = np.sin(np.outer(_gauss_nodes(panels)[0], j) * np.pi)
    diagonal = np.diag(0.5 * (j * np.pi) ** 2)
    basis.setflags(write=False)
    diagonal.setflags(write=False)
    return basis, diagonal


def stability_margin(sol: LinkSolution, modes: int = 24) -> float:
    """Lowest eigenvalue of the second variation of the energy under the end constraints.

    ``Q[eta] = int eta'**2 + alpha cos(theta - psi) eta**2 ds`` over angle perturbations
    with ``eta(0) = eta(1) = 0`` (clamps) and ``int eta sin(theta) = int eta cos(theta) = 0``
    (guided end held), discretised with ``sin(j pi s)``, ``j = 1..modes``, projected on the
    null space of the constraints, with the L2 norm. Positive means stable. For a stretched
    link this is the check at fixed effective length (the axial mode is far stiffer).

    Args:
        sol: A solution.
        modes: Number of sine modes.

    Returns:
        The eigenvalue (nondimensional, ``EI/L**3`` per unit ``eta**2``).
    """
    from scipy.linalg import eigh, null_space

    panels = max(5, math.ceil(6.0 * math.sqrt(sol.alpha) / 32))  # >= 6 nodes per 1/sqrt(alpha)
    s, wq = _gauss_nodes(panels)
    ks, d = _shape_terms(sol, s)
    theta = sol.psi - 2.0 * np.arctan2(d, ks)
    cos_gamma = 1.0 - 2.0 * d * d  # cos(theta - psi)
    basis, diagonal = _sine_basis(panels, modes)
    q = diagonal + basis.T @ (basis * (sol.alpha * cos_gamma * wq)[:, None])
    rows = np.stack([basis.T @ (np.sin(theta) * wq), basis.T @ (np.cos(theta) * wq)])
    norms = np.linalg.norm(rows, axis=1)
    # Normalised, so that a nearly straight buckled link keeps its length constraint; an
    # exactly straight one has no first-order x constraint at all.
    rows = rows[norms > 1e-250] / norms[norms > 1e-250, None]
    z = null_space(rows)
    return float(2.0 * eigh(z.T @ q @ z, eigvals_only=True)[0])


def select_stable(candidates: list[LinkSolution]) -> tuple[LinkSolution, float]:
    """The lowest-energy stable equilibrium among ``candidates``.

    Candidates are checked in order of energy and the first whose stability margin is
    above :data:`STABILITY_TOLERANCE` wins (a small negative tolerance lets the two
    branches that meet at a pitchfork both count there).

    Returns:
        The solution and its stability margin.

    Raises:
        NoSolutionError: If no candidate is stable.
    """
    for sol in sorted(candidates, key=lambda c: c.energy):
        margin = stability_margin(sol)
        if margin > STABILITY_TOLERANCE:
            return sol, margin
    raise NoSolutionError(f"none of {len(candidates)} link equilibria is stable")


def solve_link(
    x_b: float,
    y_b: float,
    *,
    length: float,
    bending_stiffness: float,
    axial_stiffness: float | None = None,
) -> LinkState:
    """Stable, lowest-energy equilibrium of one fixed-guided link, SI units.

    A one-off solve: every branch is searched (no continuation). ``x_b`` is along the link
    as cut, ``y_b`` across it; both ends are clamped along +x.

    Args:
        x_b: Guided-end x, m.
        y_b: Guided-end y, m.
        length: Link length L, m.
        bending_stiffness: EI, N m**2.
        axial_stiffness: EA, N; None for an inextensible link.

    Returns:
        The equilibrium.

    Raises:
        NoSolutionError: If the inextensible link cannot reach ``(x_b, y_b)`` (chord >= L)
            or no stable shape was found.
    """
    length = require_positive("length", length)
    ei = require_positive("bending_stiffness", bending_stiffness)
    x = require_finite("x_b", x_b) / length
    y = require_finite("y_b", y_b) / length
    rho = (
        0.0
        if axial_stiffness is None
        else ei / (require_positive("axial_stiffness", axial_stiffness) * length**2)
    )
    if rho == 0.0 and math.hypot(x, y) >= 1.0:
        raise NoSolutionError(
            f"chord={math.hypot(x_b, y_b)!r} m is not shorter than length={length!r} m: "
            "an inextensible clamped link cannot reach it (allowed: chord < length)"
        )
    sol, margin = select_stable(link_equilibria(x, y, rho=rho))
    force, moment = ei / length**2, ei / length
    return LinkState(
        force_x_n=sol.force_x * force,
        force_y_n=sol.force_y * force,
        moment_fixed_n_m=sol.moment_fixed_end * moment,  # EI_e/L_e = EI/L
        moment_guided_n_m=sol.moment_guided_end * moment,
        energy_j=sol.energy * moment,
        stability_margin=margin,
        solution=sol,
    )
