"""Gymnasium environments of the crawler, installed as ``bistable_robot.envs``.

``envs/`` sits at the top level of the source tree (design card) and installs under an import
name that cannot collide in site-packages. Gymnasium 1.x discovers no entry points, so the ids
exist only once :func:`register_envs` has run (``bistable_robot/__init__.py`` calls it)::

    import gymnasium as gym
    import bistable_robot.envs

    bistable_robot.envs.register_envs()
    env = gym.make("BistableRobot/HorizontalPaper-v0", render_mode="rgb_array")

This module imports gymnasium and the scenario registry; MuJoCo and the simulator load when an
env is made.
"""

from __future__ import annotations

import gymnasium as gym

from bistable_robot.model.scenes import SCENES

NAMESPACE = "BistableRobot"

ENV_IDS = {name: scenario.env_id for name, scenario in SCENES.items()}
"""Scenario name (:data:`bistable_robot.model.scenes.SCENES`) -> gymnasium id."""

ENTRY_POINT = "bistable_robot.envs.crawler_env:CrawlerEnv"


def register_envs() -> list[str]:
    """Register one id per scenario under ``BistableRobot/``; idempotent.

    An id already in the registry is left as it is, so a second call (or a re-import) emits
    no "overriding environment" warning. The ids carry no step-count TimeLimit: the env
    truncates itself when its time reaches ``max_episode_seconds`` (default 20 s), which holds
    for any ``control_period_s``, where a fixed number of steps would not.

    Returns:
        The ids, in :data:`ENV_IDS` order.
    """
    for scenario, env_id in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=ENTRY_POINT,
            kwargs={"scenario": scenario},
        )
    return list(ENV_IDS.values())


__all__ = ["ENTRY_POINT", "ENV_IDS", "NAMESPACE", "register_envs"]
