"""Scalar hot-path evaluation of :mod:`bistable_robot.physics.dea`: force and internal rates per step.

The simulator's actuator callback needs ``F_D`` and the ``4 N`` rates ``d xi / dt`` once per physics
step. The vectorised functions of :mod:`bistable_robot.physics.dea` cost tens of microseconds on
scalars (numpy dispatch dominates), so this module repeats the same arithmetic with
``math`` on floats, constants folded once. It is the same model, not an approximation: the
tests compare it with :func:`bistable_robot.physics.dea.dea_force` and
:func:`bistable_robot.physics.dea.internal_rates` to round-off over random states, including the
wrinkled sectors and the Gent locking errors.
"""

from __future__ import annotations

from bistable_robot.physics.dea import DEAGeometry, state_size
from bistable_robot.physics.elastomer import Elastomer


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
        self._n = state_size(material)
        # Per branch: (mu_k, 1 / (6 tau_k)), the spring modulus and the flow rate scale.
        self._branches = tuple((b.modulus_pa, 1.0 / (6.0 * b.time_s)) for b in material.branches)
        # The per-step constants in one tuple: one attribute read instead of nine per sector.
        self._constants = (
            self._lp, material.locking_a, material.locking_b, material.shear_modulus_a_pa,
            material.unstretched_thickness_m, material.permittivity_f_per_m, material.breakdown_field_v_per_m,
            self._branches,
        )  # fmt: skip

    def _sector(self, lam_y: float, xi, offset: int, voltage: float, rates: list) -> float:
        """Tension per width (N/m, zero when wrinkled) of one sector, its branches' states at
        ``xi[offset::4]`` and ``xi[offset + 1::4]``; writes each branch's ``(dxi_x, dxi_y)``
        (1/s) into ``rates`` at the same places. The dashpots follow the nominal stretches
        whether or not the sector is wrinkled."""
        lp, j_a, j_b, mu_a, lz, eps, breakdown, branches = self._constants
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
        sigma_b = 0.0  # the branches' sigma_y
        all_short_b = True
        locked_short_b = False
        k = offset
        for mu, rate_scale in branches:
            xi_x, xi_y = xi[k], xi[k + 1]
            lam_ex, lam_ey = lp / xi_x, lam_y / xi_y
            lam_ez = 1.0 / (lam_ex * lam_ey)
            ex2, ey2, ez2 = lam_ex * lam_ex, lam_ey * lam_ey, lam_ez * lam_ez
            i_b = ex2 + ey2 + ez2
            g_b = 1.0 - (i_b - 3.0) / j_b
            if g_b <= 0.0:
                raise ValueError(
                    f"network B stretched to I1 - 3 = {i_b - 3.0:.6g}, at or beyond its locking "
                    f"limit J = {j_b:g}; the Gent model admits I1 - 3 < J only"
                )
            scale = rate_scale / g_b
            rates[k] = xi_x * scale * (2.0 * ex2 - ey2 - ez2)
            rates[k + 1] = xi_y * scale * (2.0 * ey2 - ex2 - ez2)
            short_b = ey2 * lam_ex <= 1.0
            all_short_b = all_short_b and short_b
            locked_short_b = locked_short_b or (short_b and i_b - 3.0 >= j_b)
            sigma_b += mu / g_b * (ey2 - ez2)
            k += 4
        i_a = lp * lp + lam_y2 + lam_z2
        short_a = lam_y2 * lp <= 1.0
        # Same wrinkling rule as dea._tension_n_per_m: certainly compressive states carry none.
        if (short_a and (all_short_b or i_a - 3.0 >= j_a)) or locked_short_b:
            return 0.0
        g_a = 1.0 - (i_a - 3.0) / j_a
        if g_a <= 0.0:
            raise ValueError(
                f"network A stretched to I1 - 3 = {i_a - 3.0:.6g}, at or beyond its locking "
                f"limit J = {j_a:g}; the Gent model admits I1 - 3 < J only"
            )
        sigma_y = mu_a / g_a * (lam_y2 - lam_z2) + sigma_b - eps * field * field
        tension = thickness * sigma_y
        return tension if tension > 0.0 else 0.0

    def force_and_rates(self, u: float, voltage_i: float, voltage_ii: float, xi) -> tuple[float, list]:
        """Membrane force on the shuttle along +u (N) and the rates of ``xi`` (1/s).

        Args:
            u: Shuttle displacement from the bonded position (m).
            voltage_i, voltage_ii: Voltages on Sectors I and II (V).
            xi: Internal state, a sequence of 4 N floats in the order of
                :mod:`bistable_robot.physics.dea` (per branch ``xi_x_I, xi_y_I, xi_x_II, xi_y_II``).

        Returns:
            ``(force, rates)``, ``rates`` a list in the order of ``xi``; the rates do not
            depend on the voltages.
        """
        lp, l_i0, l_ii0 = self._lp, self._l_i0, self._l_ii0
        rates = [0.0] * self._n
        # y-stretches of Sectors I and II at u
        n_i = self._sector(lp * (l_i0 - u) / l_i0, xi, 0, voltage_i, rates)
        n_ii = self._sector(lp * (l_ii0 + u) / l_ii0, xi, 2, voltage_ii, rates)
        return self._width * (n_i - n_ii), rates

    def force(self, u: float, voltage_i: float, voltage_ii: float, xi) -> float:
        """Membrane force on the shuttle along +u (N); see :meth:`force_and_rates`."""
        return self.force_and_rates(u, voltage_i, voltage_ii, xi)[0]

    def rates(self, u: float, xi) -> list:
        """Rates of ``xi`` (1/s) at shuttle displacement ``u`` (m); see :meth:`force_and_rates`."""
        return self.force_and_rates(u, 0.0, 0.0, xi)[1]
