"""The cell-level USAR rescue domain (see ``maxq/README.md``).

Importing the package registers its Gymnasium envs (:mod:`maxq.domains.usar.gym_env`, loaded
when first made): ``gymnasium.make("usar_maxq/UsarAutonomous-v0")`` and
``gymnasium.make("usar_maxq/UsarSemiAutonomous-v0", render_mode="ansi")``.
"""

import gymnasium

GYM_IDS = {"autonomous": "usar_maxq/UsarAutonomous-v0",
           "semi-autonomous": "usar_maxq/UsarSemiAutonomous-v0"}
# The registered ids' TimeLimit: the task's own truncation in the env's default 9 x 9 scenes
# (TaskConfig.max_primitives: 6 primitives per cell + 50).
GYM_MAX_EPISODE_STEPS = 6 * 81 + 50

for _mode, _id in GYM_IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point="maxq.domains.usar.gym_env:UsarGymEnv",
                           max_episode_steps=GYM_MAX_EPISODE_STEPS, kwargs={"control_mode": _mode})
