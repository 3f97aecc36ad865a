"""Scalar hot-path evaluation of :mod:`bistable_robot.dea`: force and internal rates per step.

The simulator's actuator callback needs ``F_D`` and the four ``d xi / dt`` once per physics
step. The vectorised functions of :mod:`bistable_robot.dea` cost tens of microseconds on
scalars (numpy dispatch dominates), so this module repeats the same arithmetic with
``math`` on floats, constants folded once. It is the same model, not an approximation: the
tests compare it with :func:`bistable_robot.dea.dea_force` and
:func:`bistable_robot.dea.internal_rates` to round-off over random states, including the
wrinkled sectors and the Gent locking errors.
"""

from __future__ import annotations

from bistable_robot.dea import DEAGeometry
from bistable_robot.elastomer import Elastomer


class ScalarDEA:
    """``F_D`` (N) and ``d xi / dt`` (1/s) of one actuator, on floats.

    Args:
        material: The elastomer.
        geometry: The actuator geometry.
    """

    def __init__(self, material: Elastomer, geometry: DEAGeometry):
        self.material = material
        self.geometry = geometry
        self._lp = material.prestretch
        self._l_i0 = geometry.sector_length_i_m
        self._l_ii0 = geometry.sector_length_ii_m
        self._width = geometry.electrode_width_m
        self._lz = material.unstretched_thickness_m
        self._eps = material.permittivity_f_per_m
        self._mu_a, self._j_a = material.shear_modulus_a_pa, material.locking_a
        self._mu_b, self._j_b = material.shear_modulus_b_pa, material.locking_b
        self._rate_scale = material.shear_modulus_b_pa / (6.0 * material.viscosity_pa_s)
        self._breakdown = material.breakdown_field_v_per_m
        # The per-step constants in one tuple: one attribute read instead of nine per sector.
        self._constants = (
            self._lp, self._j_a, self._j_b, self._mu_a, self._mu_b, self._lz, self._eps, self._rate_scale,
            self._breakdown,
        )  # fmt: skip

    def _network_b(self, lam_y: float, xi_x: float, xi_y: float):
        """Squared elastic stretches of network B's spring, its I1 and Gent factor G_B."""
        lam_ex, lam_ey = self._lp / xi_x, lam_y / xi_y
        lam_ez = 1.0 / (lam_ex * lam_ey)
        ex2, ey2, ez2 = lam_ex * lam_ex, lam_ey * lam_ey, lam_ez * lam_ez
        i_b = ex2 + ey2 + ez2
        g_b = 1.0 - (i_b - 3.0) / self._j_b
        if g_b <= 0.0:
            raise ValueError(
                f"network B stretched to I1 - 3 = {i_b - 3.0:.6g}, at or beyond its locking "
                f"limit J = {self._j_b:g}; the Gent model admits I1 - 3 < J only"
            )
        return lam_ex, ex2, ey2, ez2, i_b, g_b

    def _sector(self, lam_y: float, xi_x: float, xi_y: float, voltage: float) -> tuple[float, float, float]:
        """Tension per width (N/m, zero when wrinkled) and ``(dxi_x, dxi_y)`` (1/s) of one
        sector, network B evaluated once for both (inlined: this runs twice per physics step).
        The dashpot follows the nominal stretches whether or not the sector is wrinkled."""
        lp, j_a, j_b, mu_a, mu_b, lz, eps, rate_scale, breakdown = self._constants
        lam_ex, lam_ey = lp / xi_x, lam_y / xi_y
        lam_ez = 1.0 / (lam_ex * lam_ey)
        ex2, ey2, ez2 = lam_ex * lam_ex, lam_ey * lam_ey, lam_ez * lam_ez
        i_b = ex2 + ey2 + ez2
        g_b = 1.0 - (i_b - 3.0) / j_b
        if g_b <= 0.0:
            self._network_b(lam_y, xi_x, xi_y)  # raises, with the message
        scale = rate_scale / g_b
        rate_x = xi_x * scale * (2.0 * ex2 - ey2 - ez2)
        rate_y = xi_y * scale * (2.0 * ey2 - ex2 - ez2)
        lam_z = 1.0 / (lp * lam_y)
        thickness = lz * lam_z  # L_z / (lam_x lam_y)
        field = voltage / thickness
        if field >= breakdown:
            raise ValueError(
                f"the true field {field:.4g} V/m of a sector reached the membrane's breakdown field "
                f"{breakdown:.4g} V/m (at {voltage:g} V on {thickness:.4g} m): the membrane "
                "breaks down"
            )
        lam_y2, lam_z2 = lam_y * lam_y, lam_z * lam_z
        i_a = lp * lp + lam_y2 + lam_z2
        short_a = lam_y2 * lp <= 1.0
        short_b = ey2 * lam_ex <= 1.0
        # Same wrinkling rule as dea._tension_n_per_m: certainly compressive states carry none.
        if (short_a and (short_b or i_a - 3.0 >= j_a)) or (short_b and i_b - 3.0 >= j_b):
            return 0.0, rate_x, rate_y
        g_a = 1.0 - (i_a - 3.0) / j_a
        if g_a <= 0.0:
            raise ValueError(
                f"network A stretched to I1 - 3 = {i_a - 3.0:.6g}, at or beyond its locking "
                f"limit J = {j_a:g}; the Gent model admits I1 - 3 < J only"
            )
        sigma_y = mu_a / g_a * (lam_y2 - lam_z2) + mu_b / g_b * (ey2 - ez2) - eps * field * field
        tension = thickness * sigma_y
        return (tension if tension > 0.0 else 0.0), rate_x, rate_y

    def force_and_rates(self, u: float, voltage_i: float, voltage_ii: float, xi) -> tuple[float, ...]:
        """Membrane force on the shuttle along +u (N) and the four rates of ``xi`` (1/s).

        Args:
            u: Shuttle displacement from the bonded position (m).
            voltage_i, voltage_ii: Voltages on Sectors I and II (V).
            xi: Internal state ``(xi_x_I, xi_y_I, xi_x_II, xi_y_II)`` (a sequence of 4 floats).

        Returns:
            ``(force, dxi_x_I, dxi_y_I, dxi_x_II, dxi_y_II)``; the rates do not depend on
            the voltages.
        """
        lp, l_i0, l_ii0 = self._lp, self._l_i0, self._l_ii0
        # y-stretches of Sectors I and II at u
        lam_i, lam_ii = lp * (l_i0 - u) / l_i0, lp * (l_ii0 + u) / l_ii0
        n_i, rx_i, ry_i = self._sector(lam_i, xi[0], xi[1], voltage_i)
        n_ii, rx_ii, ry_ii = self._sector(lam_ii, xi[2], xi[3], voltage_ii)
        return self._width * (n_i - n_ii), rx_i, ry_i, rx_ii, ry_ii

    def force(self, u: float, voltage_i: float, voltage_ii: float, xi) -> float:
        """Membrane force on the shuttle along +u (N); see :meth:`force_and_rates`."""
        return self.force_and_rates(u, voltage_i, voltage_ii, xi)[0]

    def rates(self, u: float, xi) -> tuple[float, float, float, float]:
        """Rates of ``xi`` (1/s) at shuttle displacement ``u`` (m); see :meth:`force_and_rates`."""
        return self.force_and_rates(u, 0.0, 0.0, xi)[1:]
