"""The paper's two tasks as Gymnasium environments.

Importing this package registers ``eqsb3/BallChase-v0`` and ``eqsb3/Goalie-v0``.
It knows nothing of :mod:`eqsb3` (the arrows point one way).
"""

from gymnasium.envs.registration import register, registry

# Time limits: the scripted ball policy needs about 23 steps (a random one rarely gets the
# ball within 200); a default goalie shot lasts about 30 steps and at most about 90.
_ENVS = {
    "eqsb3/BallChase-v0": dict(entry_point="eqsb3_envs.ball:BallChaseEnv", max_episode_steps=200),
    "eqsb3/Goalie-v0": dict(entry_point="eqsb3_envs.goalie:GoalieEnv", max_episode_steps=200),
}

for _env_id, _spec in _ENVS.items():
    if _env_id not in registry:
        register(id=_env_id, **_spec)

__all__: list[str] = []
