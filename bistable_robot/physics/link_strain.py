"""The links' largest surface strain between the stable states, to check against PETG's yield.

A link of effective width ``w``
(:attr:`~bistable_robot.physics.mechanism.MechanismParams.effective_link_width_m`) bent to the
moment ``M`` strains its edge fibres by ``M (w / 2) / (E I)`` (Euler-Bernoulli), and a stretched
link adds its mean axial strain ``eps`` (:mod:`bistable_robot.physics.beam`). In the beam
module's units (moments in ``EI / L``) the bending part is ``m w / (2 L)``: the modulus drops
out, so the strain is geometry alone. The largest moment along a link is the elastica's own
(:attr:`~bistable_robot.physics.beam.LinkSolution.largest_moment`), which may lie inside the
link, not at a clamp.

Where: the followed path's samples (:func:`~bistable_robot.physics.mechanism._samples`, the
cached march the stable states come from) between the two stable states a1 and a5, plus a5 itself:
the travel the shuttle makes in a gait. Past a5 the links are pressed further only by the
membrane against their stop, a state the gait does not dwell in.
"""

from __future__ import annotations

from dataclasses import dataclass

from bistable_robot.physics.mechanism import MechanismParams, _local, _samples
from bistable_robot.physics.mechanism_states import equilibria


@dataclass(frozen=True)
class LinkStrain:
    """The largest edge strain of the links over the travel a1-a5.

    Attributes:
        strain: Its largest value, ``bending + |axial|`` at the worst displacement (-).
        displacement_m: Where along the travel (m from a1's side, the mechanism's ``d``).
        bending: Its bending part there (-).
        axial: The link's mean axial strain there (-; negative in compression).
    """

    strain: float
    displacement_m: float
    bending: float
    axial: float


def largest_link_strain(
    params: MechanismParams, *, axial_stretch: bool = True, states: dict | None = None
) -> LinkStrain:
    """The links' largest edge strain between the stable states (see the module docstring);
    ``states``: the links' :func:`equilibria`, where the caller has them already.

    Raises:
        ValueError: The links are not bi-stable (no a5; :func:`equilibria` names the bias).
    """
    states = equilibria(params, axial_stretch=axial_stretch) if states is None else states
    a1, a5 = states["a1_m"], states["a5_m"]
    path = _samples(params, axial_stretch)[0]
    rho = params.axial_compliance if axial_stretch else 0.0
    nearest = min(range(len(path.displacement_m)), key=lambda i: abs(path.displacement_m[i] - a5))
    at_a5 = _local(a5, params, rho, (path.solutions[nearest],))[0]
    candidates = [(float(d), s) for d, s in zip(path.displacement_m, path.solutions, strict=True)]
    candidates = [(d, s) for d, s in candidates if s is not None and a1 <= d <= a5] + [(a5, at_a5)]
    half_width_over_length = 0.5 * params.effective_link_width_m / params.link_length_m

    def strain(solution) -> float:
        return solution.largest_moment * half_width_over_length + abs(solution.stretch)

    d, worst = max(candidates, key=lambda c: strain(c[1]))
    bending = worst.largest_moment * half_width_over_length
    return LinkStrain(strain=strain(worst), displacement_m=d, bending=bending, axial=worst.stretch)
