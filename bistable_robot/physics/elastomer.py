"""The dielectric elastomer: Gent network A in parallel with N Gent-Maxwell branches (paper Eq. 1).

The membrane is VHB 4910. The paper's Fig. 2d (it says "Bergstrom-Boyce") has two networks:
network A, a Gent spring at equilibrium, in parallel with network B, a Gent spring in series
with a Newtonian dashpot. VHB relaxes over many decades of time, so network B is generalised
here to N such branches (a Prony series of Gent-Maxwell arms, each with its own modulus
``mu_k`` and relaxation time ``tau_k``, dashpot viscosity ``eta_k = mu_k tau_k``); one branch is
the paper's two-network law. Stretches are principal, x and y in the membrane plane and z
through the thickness, with incompressibility ``lam_z = 1 / (lam_x lam_y)``. Branch k's dashpot
stretches ``xi_x, xi_y`` (``xi_z = 1 / (xi_x xi_y)``) split its stretch as ``lam = lam_e * xi``,
so its spring sees the elastic stretches ``lam_e = lam / xi``.

Free energy per unit reference volume (Gent form)::

    W_A = -(mu_A J_A / 2) ln(1 - (I_A - 3) / J_A),       I_A = lam_x^2 + lam_y^2 + lam_z^2
    W_k = -(mu_k J_B / 2) ln(1 - (I_k - 3) / J_B),       I_k = lam_ex^2 + lam_ey^2 + lam_ez^2

In plane stress (``sigma_z = 0`` fixes the pressure) the true in-plane stresses are
``sigma_i = lam_i dW/dlam_i - eps E^2`` with ``W = W_A + sum_k W_k`` written in ``lam_x, lam_y``
alone and ``E`` the true field through the current thickness. For ``sigma_y`` and one branch this
is the paper's Eq. (1); ``sigma_x`` follows by swapping x and y.

Flow rule of each branch (docs/sources.md, Flow rule; the Zhao-Koh-Suo form): with
``s_i = mu_k lam_ei^2 / G_k`` (``G_k = 1 - (I_k - 3) / J_B``) and ``d_i = (d xi_i / dt) / xi_i``,
the dashpot flows as ``d_i = (s_i - mean(s)) / (2 eta_k)``, i.e.
``d_y = (2 s_y - s_x - s_z) / (6 eta_k)``. The rate of energy dissipated, ``-dW_k/dt`` at fixed
``lam``, is then ``2 eta_k (d_x^2 + d_y^2 + d_z^2)``, never negative; linearised about
``xi = lam`` every ``ln xi_i`` relaxes toward ``ln lam_i`` with the time constant ``tau_k``
(both checked in ``tests/physics/test_elastomer.py``). The flow is Newtonian in every branch; the
power-law flow of the Bergstrom-Boyce model proper is not built (docs/sources.md, Flow rule: at
gait-level stress it is about 100 times slower than where it was fitted, so it would damp
even less).

Internal state. ``xi_x`` and ``xi_y`` carry the branch as their leading axis, shape
``(N,) + shape``, fastest-listed branch first (:attr:`Elastomer.branches`); a scalar or an
array of the stretches' shape stands for every branch at that value (``xi = lam``: all
relaxed).

All functions broadcast over numpy arrays; all quantities are SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from bistable_robot.util.checks import require_in_range, require_positive

EPSILON_0_F_PER_M = 8.8541878188e-12
"""Vacuum permittivity (F/m): the CODATA 2022 value (NIST), ``scipy.constants.epsilon_0`` of
scipy 1.17 (older scipy holds CODATA 2018's 8.8541878128e-12). Written out, not imported:
importing scipy.constants costs every process 15 ms."""

MAX_BRANCHES = 6
"""Branch slots of :class:`Elastomer` (``branch_1_*`` to ``branch_6_*``)."""


class Branch(NamedTuple):
    """One Gent-Maxwell branch: spring modulus (Pa) and linearised relaxation time (s)."""

    modulus_pa: float
    time_s: float

    @property
    def viscosity_pa_s(self) -> float:
        """Dashpot viscosity ``eta = mu tau`` (Pa s)."""
        return self.modulus_pa * self.time_s


_WANG = "literature prior: Wang et al., JMPS 2016, VHB 4910 multi-branch fit"
_TAIL = (
    "assumption: the fast tail, 100 kPa per decade at 1-100 ms (measured on this model: it damps the "
    "shuttle at 0.05-0.08 of critical, where the quasi-static VHB fits leave 2e-4); sensitivity: "
    "branch_count=1"
)


MIN_MODULUS_PA, MAX_MODULUS_PA = 100.0, 10e6
"""Range of every spring modulus (Pa): soft elastomers, from gels to stiff rubbers."""


@dataclass(frozen=True)
class Elastomer:
    """Material parameters of the pre-stretched VHB 4910 membrane.

    The relaxation spectrum: ``branch_count`` branches, the first ``branch_count`` slots. The
    default is four: Wang et al.'s (JMPS 2016) fastest branch (26.06 kPa, 0.607 s; the
    paper's network B) and a fast tail of 100 kPa at 100, 10 and 1 ms, which the quasi-static
    fits cannot see and without which the shuttle rings at 2e-4 of critical damping
    (docs/sources.md, Membrane damping). Slots 5 and 6 hold Wang's slow branches (26.53 kPa / 6.56 s,
    10.83 kPa / 61.25 s): ``branch_count=6`` switches them on. They are off by default
    because nothing the benches or the calibration read waits for them: the strokes are read
    relaxed (docs/sources.md, Membrane damping: 3 s after a step they are not relaxed and cut the h = 4 mm
    stroke to 3.3 mm), and within a gait they are a stiffening of the membrane of a few
    per cent, not a time scale. ``shear_modulus_a_pa`` is calibrated against the I-DEA stroke.

    Attributes:
        shear_modulus_a_pa: Shear modulus mu_A of the equilibrium network A (Pa).
        locking_a: Gent locking parameter J_A of network A (100-105, docs/sources.md, Elastomer (VHB 4910)).
        branch_count: Number of Maxwell branches used, 1 to 6 (the first slots).
        branch_1_modulus_pa ... branch_6_modulus_pa: Spring modulus mu_k of each slot (Pa).
        branch_1_time_s ... branch_6_time_s: Relaxation time tau_k = eta_k / mu_k of each slot (s).
        locking_b: Gent locking parameter of every branch's spring. No fit pins it: the
            branches stay near their own reference (``lam_e`` close to 1, Gent factor about
            1), so it barely matters; we take J_B = J_A (docs/sources.md, Elastomer (VHB 4910)).
        relative_permittivity: Relative permittivity of VHB 4910 (4.8, Wang et al., JMPS 2016).
        unstretched_thickness_m: Thickness L_z of the film before pre-stretch (m); 1 mm VHB 4910.
        prestretch: Equal-biaxial pre-stretch lam_p held by the frame (paper: 4.5 x 4.5).
        breakdown_field_v_per_m: Electric breakdown strength of the pre-stretched film (V/m).
            Huang, Shian, Diebold, Suo and Clarke (APL 101, 122905, 2012) measured, for the
            VHB acrylic, E_B = 51 h^-0.25 lam^0.63 (E_B in MV/m, h the stretched thickness in
            mm, as we read their fit); at h = 49.4 um and lam = 4.5 that is about 280 MV/m.
            A constant: the mild rise of E_B as the active sector thins is neglected.
    """

    shear_modulus_a_pa: float = field(default=15e3, metadata={"source": "literature prior: Wang 2016, G_eq"})
    locking_a: float = field(
        default=100.0,
        metadata={"source": "literature prior: one-dashpot reading of Wang 2016 and Hossain 2012, J 100-105"},
    )
    branch_count: int = field(
        default=4, metadata={"source": "modelling choice: Wang 2016's fastest branch and the fast tail"}
    )
    branch_1_modulus_pa: float = field(default=26.06e3, metadata={"source": _WANG})
    branch_1_time_s: float = field(default=0.607, metadata={"source": _WANG})
    branch_2_modulus_pa: float = field(default=100e3, metadata={"source": _TAIL})
    branch_2_time_s: float = field(default=0.1, metadata={"source": _TAIL})
    branch_3_modulus_pa: float = field(default=100e3, metadata={"source": _TAIL})
    branch_3_time_s: float = field(default=0.01, metadata={"source": _TAIL})
    branch_4_modulus_pa: float = field(default=100e3, metadata={"source": _TAIL})
    branch_4_time_s: float = field(default=0.001, metadata={"source": _TAIL})
    branch_5_modulus_pa: float = field(default=26.53e3, metadata={"source": _WANG})
    branch_5_time_s: float = field(default=6.56, metadata={"source": _WANG})
    branch_6_modulus_pa: float = field(default=10.83e3, metadata={"source": _WANG})
    branch_6_time_s: float = field(default=61.25, metadata={"source": _WANG})
    locking_b: float = field(default=100.0, metadata={"source": "assumption: J_B = J_A (no datum pins it)"})
    relative_permittivity: float = field(default=4.8, metadata={"source": "literature prior: Wang 2016"})
    unstretched_thickness_m: float = field(default=1e-3, metadata={"source": "paper: VHB 4910, 1 mm"})
    prestretch: float = field(default=4.5, metadata={"source": "paper: pre-stretched 4.5 x 4.5"})
    breakdown_field_v_per_m: float = field(
        default=2.8e8, metadata={"source": "literature prior: Huang et al., APL 101, 122905 (2012)"}
    )

    def __post_init__(self):
        # Physical ranges, wide enough for any soft elastomer (a value typed in kPa, MV/m or
        # mm gets the unit hint): moduli 100 Pa-10 MPa, times 10 us-1 day, fields to 2 GV/m.
        require_in_range("shear_modulus_a_pa", self.shear_modulus_a_pa, MIN_MODULUS_PA, MAX_MODULUS_PA)
        require_positive("locking_a", self.locking_a)  # J to infinity: neo-Hookean, still physical
        if type(self.branch_count) is not int or not 1 <= self.branch_count <= MAX_BRANCHES:
            raise ValueError(
                f"branch_count={self.branch_count!r} must be an integer from 1 to {MAX_BRANCHES} "
                "(the Maxwell branches used)"
            )
        for k in range(1, MAX_BRANCHES + 1):
            modulus = getattr(self, f"branch_{k}_modulus_pa")
            require_in_range(f"branch_{k}_modulus_pa", modulus, MIN_MODULUS_PA, MAX_MODULUS_PA)
            require_in_range(f"branch_{k}_time_s", getattr(self, f"branch_{k}_time_s"), 1e-5, 1e5)
        require_positive("locking_b", self.locking_b)
        require_in_range("relative_permittivity", self.relative_permittivity, 1.0, 100.0)
        require_in_range(
            "unstretched_thickness_m", self.unstretched_thickness_m, 0.0, 10e-3, low_inclusive=False
        )
        require_in_range("breakdown_field_v_per_m", self.breakdown_field_v_per_m, 1e6, 2e9)
        # The pre-stretched state must lie inside network A's locking limit, else the
        # frame would hold an infinite stress. The bound quoted in the message neglects
        # the lam^-4 term of I1 (0.002 at the paper's 4.5), so it is "about".
        require_in_range("prestretch", self.prestretch, 1.0, 10.0)
        lam = self.prestretch
        if 2.0 * lam**2 + lam**-4 - 3.0 >= self.locking_a:
            lam_lock = math.sqrt((self.locking_a + 3.0) / 2.0)
            raise ValueError(
                f"prestretch={self.prestretch!r} is outside the allowed range [1, about {lam_lock:.4g}): "
                f"an equal-biaxial stretch at or beyond the locking of network A "
                f"(locking_a={self.locking_a!r})"
            )

    @property
    def branches(self) -> tuple[Branch, ...]:
        """The ``branch_count`` branches in use, in slot order."""
        return tuple(
            Branch(getattr(self, f"branch_{k}_modulus_pa"), getattr(self, f"branch_{k}_time_s"))
            for k in range(1, self.branch_count + 1)
        )

    @property
    def branch_moduli_pa(self) -> np.ndarray:
        """``mu_k`` of the branches in use (Pa), shape (N,)."""
        return np.array([b.modulus_pa for b in self.branches])

    @property
    def branch_times_s(self) -> np.ndarray:
        """``tau_k`` of the branches in use (s), shape (N,)."""
        return np.array([b.time_s for b in self.branches])

    @property
    def permittivity_f_per_m(self) -> float:
        """Absolute permittivity eps = eps_r eps0 (F/m)."""
        return self.relative_permittivity * EPSILON_0_F_PER_M

    @property
    def prestretched_thickness_m(self) -> float:
        """Thickness after the equal-biaxial pre-stretch, L_z / lam_p^2 (m)."""
        return self.unstretched_thickness_m / self.prestretch**2


def thickness_m(lam_x, lam_y, material: Elastomer):
    """Current thickness ``L_z / (lam_x lam_y)`` (m) of an incompressible membrane."""
    return material.unstretched_thickness_m / (np.asarray(lam_x) * np.asarray(lam_y))


def field_v_per_m(voltage_v, lam_x, lam_y, material: Elastomer):
    """True electric field ``V / t`` (V/m) through the current thickness."""
    return np.asarray(voltage_v) / thickness_m(lam_x, lam_y, material)


def maxwell_stress_pa(field, material: Elastomer):
    """Maxwell stress ``eps E^2`` (Pa) of an ideal dielectric, E the true field (V/m)."""
    return material.permittivity_f_per_m * np.asarray(field) ** 2


def _gent_factor(i1, locking: float, network: str):
    """``G = 1 - (I1 - 3) / J``; raises if any state is at or beyond the locking limit."""
    g = 1.0 - (i1 - 3.0) / locking
    if np.any(g <= 0.0):
        worst = float(np.max(np.asarray(i1) - 3.0))
        raise ValueError(
            f"network {network} stretched to I1 - 3 = {worst:.6g}, at or beyond its locking "
            f"limit J = {locking:g}; the Gent model admits I1 - 3 < J only"
        )
    return g


def _per_branch(xi_x, xi_y, lam_x, lam_y, material: Elastomer):
    """``xi_x, xi_y`` with the branch as leading axis, and ``(mu_k, tau_k)`` shaped to broadcast
    against them. A value without the branch axis (a scalar, or of the stretches' shape)
    stands for every branch."""
    xi_x, xi_y = np.asarray(xi_x, float), np.asarray(xi_y, float)
    n = material.branch_count
    rank = max(np.ndim(lam_x), np.ndim(lam_y))
    expand = []
    for xi in (xi_x, xi_y):
        if xi.ndim <= rank:  # no branch axis: the same state in every branch
            xi = xi[None]
        elif xi.shape[0] != n:
            raise ValueError(
                f"internal state has {xi.shape[0]} branches on its leading axis, the material "
                f"{n} (branch_count)"
            )
        expand.append(xi)
    shape = np.broadcast_shapes(expand[0].shape, expand[1].shape, (n,) + (1,) * rank)
    xi_x, xi_y = (np.broadcast_to(xi, shape) for xi in expand)
    tail = (1,) * (len(shape) - 1)
    return (
        xi_x,
        xi_y,
        material.branch_moduli_pa.reshape((n, *tail)),
        material.branch_times_s.reshape((n, *tail)),
    )


def _elastic_stretches(lam_x, lam_y, xi_x, xi_y):
    """Elastic stretches ``lam_e = lam / xi`` of a branch's spring, (x, y, z)."""
    lam_ex = np.asarray(lam_x) / np.asarray(xi_x)
    lam_ey = np.asarray(lam_y) / np.asarray(xi_y)
    return lam_ex, lam_ey, 1.0 / (lam_ex * lam_ey)


def free_energy_density_j_per_m3(lam_x, lam_y, xi_x, xi_y, material: Elastomer):
    """Elastic free energy of the networks per unit reference volume (J/m^3).

    Args:
        lam_x, lam_y: In-plane principal stretches (relative to the unstretched film).
        xi_x, xi_y: Internal (dashpot) stretches, branch first (module docstring).
        material: The elastomer.

    Returns:
        ``(w_a, w_b)``: Gent energies of network A and of the branches' springs, summed (J/m^3).
    """
    lam_x, lam_y = np.asarray(lam_x, float), np.asarray(lam_y, float)
    xi_x, xi_y, mu, _ = _per_branch(xi_x, xi_y, lam_x, lam_y, material)
    i_a = lam_x**2 + lam_y**2 + (lam_x * lam_y) ** -2
    i_b = sum(s**2 for s in _elastic_stretches(lam_x, lam_y, xi_x, xi_y))
    g_a = _gent_factor(i_a, material.locking_a, "A")
    g_b = _gent_factor(i_b, material.locking_b, "B")
    w_a = -0.5 * material.shear_modulus_a_pa * material.locking_a * np.log(g_a)
    w_b = np.sum(-0.5 * mu * material.locking_b * np.log(g_b), axis=0)
    return w_a, w_b


def elastic_stress(lam_x, lam_y, xi_x, xi_y, material: Elastomer):
    """True in-plane stress of the networks without the field (Pa), plane stress.

    Args:
        lam_x, lam_y: In-plane principal stretches (relative to the unstretched film).
        xi_x, xi_y: Internal (dashpot) stretches, branch first (module docstring).
        material: The elastomer.

    Returns:
        ``(sigma_x, sigma_y)`` in Pa, broadcast shape of the stretches.

    Raises:
        ValueError: If network A or a branch is at or beyond its Gent locking limit.
    """
    lam_x, lam_y = np.asarray(lam_x, float), np.asarray(lam_y, float)
    xi_x, xi_y, mu, _ = _per_branch(xi_x, xi_y, lam_x, lam_y, material)
    lam_z = 1.0 / (lam_x * lam_y)
    g_a = _gent_factor(lam_x**2 + lam_y**2 + lam_z**2, material.locking_a, "A")
    lam_ex, lam_ey, lam_ez = _elastic_stretches(lam_x, lam_y, xi_x, xi_y)
    g_b = _gent_factor(lam_ex**2 + lam_ey**2 + lam_ez**2, material.locking_b, "B")
    mu_a = material.shear_modulus_a_pa / g_a
    mu_b = mu / g_b
    sigma_x = mu_a * (lam_x**2 - lam_z**2) + np.sum(mu_b * (lam_ex**2 - lam_ez**2), axis=0)
    sigma_y = mu_a * (lam_y**2 - lam_z**2) + np.sum(mu_b * (lam_ey**2 - lam_ez**2), axis=0)
    return sigma_x, sigma_y


def cauchy_stress(lam_x, lam_y, xi_x, xi_y, field_v_per_m, material: Elastomer):
    """True in-plane stress of the membrane under a through-thickness field (Pa), Eq. (1).

    Plane stress (``sigma_z = 0``) with incompressibility; the ideal-dielectric Maxwell
    stress ``eps E^2`` is subtracted from both in-plane components.

    Args:
        lam_x, lam_y: In-plane principal stretches (relative to the unstretched film).
        xi_x, xi_y: Internal (dashpot) stretches of network B; ``xi = lam`` is the relaxed
            state, in which network B carries no stress.
        field_v_per_m: True electric field through the current thickness (V/m); see
            ``field_v_per_m()``.
        material: The elastomer.

    Returns:
        ``(sigma_x, sigma_y)`` in Pa, broadcast shape of the inputs.

    Raises:
        ValueError: If either network is at or beyond its Gent locking limit.
    """
    sigma_x, sigma_y = elastic_stress(lam_x, lam_y, xi_x, xi_y, material)
    maxwell = maxwell_stress_pa(field_v_per_m, material)
    return sigma_x - maxwell, sigma_y - maxwell


def internal_rates(lam_x, lam_y, xi_x, xi_y, material: Elastomer):
    """Rates of the dashpot stretches by the flow rule (1/s; docs/sources.md, Flow rule).

    The field does not enter: the dielectric is ideal, so only each branch's spring drives
    its dashpot.

    Args:
        lam_x, lam_y: In-plane principal stretches.
        xi_x, xi_y: Internal (dashpot) stretches, branch first (module docstring).
        material: The elastomer.

    Returns:
        ``(dxi_x_dt, dxi_y_dt)`` in 1/s, each of shape ``(N,) + shape``.

    Raises:
        ValueError: If a branch is at or beyond its locking limit.
    """
    xi_x, xi_y, _, tau = _per_branch(xi_x, xi_y, lam_x, lam_y, material)
    lam_ex, lam_ey, lam_ez = _elastic_stretches(lam_x, lam_y, xi_x, xi_y)
    g_b = _gent_factor(lam_ex**2 + lam_ey**2 + lam_ez**2, material.locking_b, "B")
    scale = 1.0 / (6.0 * tau * g_b)  # mu_k / (6 eta_k G_k)
    dxi_x = xi_x * scale * (2.0 * lam_ex**2 - lam_ey**2 - lam_ez**2)
    dxi_y = xi_y * scale * (2.0 * lam_ey**2 - lam_ex**2 - lam_ez**2)
    return dxi_x, dxi_y


def exponential_rate(current, target, tau_s, dt_s):
    """Rate that makes one explicit-Euler step land on the exact exponential relaxation.

    ``(target - current) * (1 - exp(-dt/tau)) / dt``: an Euler step of length ``dt_s`` with
    this rate gives ``target + (current - target) exp(-dt/tau)``, stable for any ``dt`` (MuJoCo
    integrates activations by explicit Euler, docs/sources.md, Euler activations). With
    ``target = lam`` and ``tau_s`` a branch's time it is that branch's flow rule linearised
    about the relaxed state.

    Args:
        current: Present value of the state (any units).
        target: Value it relaxes to, same units.
        tau_s: Relaxation time (s), > 0.
        dt_s: Integration step (s), > 0.

    Returns:
        The rate, units of the state per second.
    """
    require_positive("tau_s", tau_s)
    require_positive("dt_s", dt_s)
    return (np.asarray(target) - np.asarray(current)) * (-np.expm1(-dt_s / tau_s)) / dt_s
