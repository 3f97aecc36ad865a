"""The dielectric elastomer: a two-network Gent solid with a Newtonian dashpot (paper Eq. 1).

The membrane is VHB 4910, modelled as in the paper's Fig. 2d (it says "Bergstrom-Boyce"):
network A, a Gent spring at equilibrium, in parallel with network B, a Gent spring in
series with a Newtonian dashpot of viscosity ``eta``. Stretches are principal, x and y in
the membrane plane and z through the thickness, with incompressibility
``lam_z = 1 / (lam_x lam_y)``. The dashpot's internal stretches ``xi_x, xi_y`` (with
``xi_z = 1 / (xi_x xi_y)``) split network B's stretch as ``lam = lam_e * xi``, so the spring
of network B sees the elastic stretches ``lam_e = lam / xi``.

Free energy per unit reference volume (Gent form)::

    W_A = -(mu_A J_A / 2) ln(1 - (I_A - 3) / J_A),   I_A = lam_x^2 + lam_y^2 + lam_z^2
    W_B = -(mu_B J_B / 2) ln(1 - (I_B - 3) / J_B),   I_B = lam_ex^2 + lam_ey^2 + lam_ez^2

In plane stress (``sigma_z = 0`` fixes the pressure) the true in-plane stresses are
``sigma_i = lam_i dW/dlam_i - eps E^2`` with ``W = W_A + W_B`` written in ``lam_x, lam_y``
alone and ``E`` the true field through the current thickness. For ``sigma_y`` this is the
paper's Eq. (1); ``sigma_x`` follows by swapping x and y.

Flow rule (FIELD_NOTES section 2, the Zhao-Koh-Suo form): with ``s_i = mu_B lam_ei^2 / G_B``
(``G_B = 1 - (I_B - 3) / J_B``) and ``d_i = (d xi_i / dt) / xi_i``, the dashpot flows as
``d_i = (s_i - mean(s)) / (2 eta)``, i.e. ``d_y = (2 s_y - s_x - s_z) / (6 eta)``. The rate of
energy dissipated, ``-dW_B/dt`` at fixed ``lam``, is then ``2 eta (d_x^2 + d_y^2 + d_z^2)``, never
negative; linearised about ``xi = lam`` every ``ln xi_i`` relaxes toward ``ln lam_i`` with the
time constant ``tau = eta / mu_B`` (both checked in ``tests/test_elastomer.py``).

All functions broadcast over numpy arrays; all quantities are SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.constants import epsilon_0

from bistable_robot._checks import require_in_range, require_positive


@dataclass(frozen=True)
class Elastomer:
    """Material parameters of the pre-stretched VHB 4910 membrane.

    Defaults are the single-dashpot mapping of FIELD_NOTES section 2 (Wang et al., JMPS 2016,
    multi-branch fit: G_eq 15.36 kPa, fastest branch 26.06 kPa / 0.607 s); ``shear_modulus_a_pa``
    is to be calibrated against the I-DEA stroke.

    Attributes:
        shear_modulus_a_pa: Shear modulus mu_A of the equilibrium network A (Pa).
        locking_a: Gent locking parameter J_A of network A (dimensionless, FIELD_NOTES 100-105).
        shear_modulus_b_pa: Shear modulus mu_B of the viscous network B (Pa).
        locking_b: Gent locking parameter J_B of network B. No fit pins it: network B stays
            near its own reference (``lam_e`` close to 1, where the Gent factor is about 1), so
            it barely matters; we take J_B = J_A as the FIELD_NOTES single-dashpot mapping does.
        viscosity_pa_s: Dashpot viscosity eta (Pa s); 16 kPa s with mu_B gives tau about 0.6 s.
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
    locking_a: float = field(default=100.0, metadata={"source": "literature prior: FIELD_NOTES, J 100-105"})
    shear_modulus_b_pa: float = field(
        default=26e3, metadata={"source": "literature prior: Wang 2016, fastest branch 26.06 kPa"}
    )
    locking_b: float = field(default=100.0, metadata={"source": "assumption: J_B = J_A (no datum pins it)"})
    viscosity_pa_s: float = field(
        default=16e3, metadata={"source": "literature prior: Wang 2016, branch time 0.607 s with mu_B"}
    )
    relative_permittivity: float = field(default=4.8, metadata={"source": "literature prior: Wang 2016"})
    unstretched_thickness_m: float = field(default=1e-3, metadata={"source": "paper: VHB 4910, 1 mm"})
    prestretch: float = field(default=4.5, metadata={"source": "paper: pre-stretched 4.5 x 4.5"})
    breakdown_field_v_per_m: float = field(
        default=2.8e8, metadata={"source": "literature prior: Huang et al., APL 101, 122905 (2012)"}
    )

    def __post_init__(self):
        require_positive("shear_modulus_a_pa", self.shear_modulus_a_pa)
        require_positive("locking_a", self.locking_a)
        require_positive("shear_modulus_b_pa", self.shear_modulus_b_pa)
        require_positive("locking_b", self.locking_b)
        require_positive("viscosity_pa_s", self.viscosity_pa_s)
        require_in_range("relative_permittivity", self.relative_permittivity, 1.0, math.inf)
        require_positive("unstretched_thickness_m", self.unstretched_thickness_m)
        require_positive("breakdown_field_v_per_m", self.breakdown_field_v_per_m)
        # The pre-stretched state must lie inside network A's locking limit, else the
        # frame would hold an infinite stress. The bound quoted in the message neglects
        # the lam^-4 term of I1 (0.002 at the paper's 4.5), so it is "about".
        require_in_range("prestretch", self.prestretch, 1.0, math.inf)
        lam = self.prestretch
        if 2.0 * lam**2 + lam**-4 - 3.0 >= self.locking_a:
            lam_lock = math.sqrt((self.locking_a + 3.0) / 2.0)
            raise ValueError(
                f"prestretch={self.prestretch!r} is outside the allowed range [1, about {lam_lock:.4g}): "
                f"an equal-biaxial stretch at or beyond the locking of network A "
                f"(locking_a={self.locking_a!r})"
            )

    @property
    def relaxation_time_s(self) -> float:
        """Linearised relaxation time of network B, tau = eta / mu_B (s)."""
        return self.viscosity_pa_s / self.shear_modulus_b_pa

    @property
    def permittivity_f_per_m(self) -> float:
        """Absolute permittivity eps = eps_r eps_0 (F/m)."""
        return self.relative_permittivity * epsilon_0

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


def _network_b_elastic_stretches(lam_x, lam_y, xi_x, xi_y):
    """Elastic stretches ``lam_e = lam / xi`` of network B's spring, (x, y, z)."""
    lam_ex = np.asarray(lam_x) / np.asarray(xi_x)
    lam_ey = np.asarray(lam_y) / np.asarray(xi_y)
    return lam_ex, lam_ey, 1.0 / (lam_ex * lam_ey)


def free_energy_density_j_per_m3(lam_x, lam_y, xi_x, xi_y, material: Elastomer):
    """Elastic free energy of the two networks per unit reference volume (J/m^3).

    Args:
        lam_x, lam_y: In-plane principal stretches (relative to the unstretched film).
        xi_x, xi_y: Internal (dashpot) stretches of network B.
        material: The elastomer.

    Returns:
        ``(w_a, w_b)``: Gent energies of network A and of network B's spring (J/m^3).
    """
    lam_x, lam_y = np.asarray(lam_x, float), np.asarray(lam_y, float)
    i_a = lam_x**2 + lam_y**2 + (lam_x * lam_y) ** -2
    lam_e = _network_b_elastic_stretches(lam_x, lam_y, xi_x, xi_y)
    i_b = sum(s**2 for s in lam_e)
    g_a = _gent_factor(i_a, material.locking_a, "A")
    g_b = _gent_factor(i_b, material.locking_b, "B")
    w_a = -0.5 * material.shear_modulus_a_pa * material.locking_a * np.log(g_a)
    w_b = -0.5 * material.shear_modulus_b_pa * material.locking_b * np.log(g_b)
    return w_a, w_b


def elastic_stress(lam_x, lam_y, xi_x, xi_y, material: Elastomer):
    """True in-plane stress of the two networks without the field (Pa), plane stress.

    Args:
        lam_x, lam_y: In-plane principal stretches (relative to the unstretched film).
        xi_x, xi_y: Internal (dashpot) stretches of network B.
        material: The elastomer.

    Returns:
        ``(sigma_x, sigma_y)`` in Pa, broadcast shape of the inputs.

    Raises:
        ValueError: If either network is at or beyond its Gent locking limit.
    """
    lam_x, lam_y = np.asarray(lam_x, float), np.asarray(lam_y, float)
    lam_z = 1.0 / (lam_x * lam_y)
    g_a = _gent_factor(lam_x**2 + lam_y**2 + lam_z**2, material.locking_a, "A")
    lam_ex, lam_ey, lam_ez = _network_b_elastic_stretches(lam_x, lam_y, xi_x, xi_y)
    g_b = _gent_factor(lam_ex**2 + lam_ey**2 + lam_ez**2, material.locking_b, "B")
    mu_a = material.shear_modulus_a_pa / g_a
    mu_b = material.shear_modulus_b_pa / g_b
    sigma_x = mu_a * (lam_x**2 - lam_z**2) + mu_b * (lam_ex**2 - lam_ez**2)
    sigma_y = mu_a * (lam_y**2 - lam_z**2) + mu_b * (lam_ey**2 - lam_ez**2)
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
    """Rates of the dashpot stretches by the flow rule of FIELD_NOTES section 2 (1/s).

    The field does not enter: the dielectric is ideal, so only network B's spring drives
    the dashpot.

    Args:
        lam_x, lam_y: In-plane principal stretches.
        xi_x, xi_y: Internal (dashpot) stretches of network B.
        material: The elastomer.

    Returns:
        ``(dxi_x_dt, dxi_y_dt)`` in 1/s, broadcast shape of the inputs.

    Raises:
        ValueError: If network B is at or beyond its locking limit.
    """
    xi_x, xi_y = np.asarray(xi_x, float), np.asarray(xi_y, float)
    lam_ex, lam_ey, lam_ez = _network_b_elastic_stretches(lam_x, lam_y, xi_x, xi_y)
    g_b = _gent_factor(lam_ex**2 + lam_ey**2 + lam_ez**2, material.locking_b, "B")
    scale = material.shear_modulus_b_pa / (6.0 * material.viscosity_pa_s * g_b)
    dxi_x = xi_x * scale * (2.0 * lam_ex**2 - lam_ey**2 - lam_ez**2)
    dxi_y = xi_y * scale * (2.0 * lam_ey**2 - lam_ex**2 - lam_ez**2)
    return dxi_x, dxi_y


def exponential_rate(current, target, tau_s, dt_s):
    """Rate that makes one explicit-Euler step land on the exact exponential relaxation.

    ``(target - current) * (1 - exp(-dt/tau)) / dt``: an Euler step of length ``dt_s`` with
    this rate gives ``target + (current - target) exp(-dt/tau)``, stable for any ``dt`` (MuJoCo
    integrates activations by explicit Euler, FIELD_NOTES section 3, item 5). With
    ``target = lam`` and ``tau_s = material.relaxation_time_s`` it is the flow rule linearised
    about the relaxed state; ``internal_rates`` itself is safe under Euler while
    ``dt_s`` is well below ``tau_s`` (0.6 s by default).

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
