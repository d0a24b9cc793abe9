"""eqsb3: Extended Q-learning (Enokida et al., RoboCup 2000) for Stable-Baselines3.

Public names: :class:`EQ` (the algorithm), :class:`RBFPolicy` (its policy), :class:`UnificationCallback`
(the unification stage) and :class:`Growth` (its optional growth rule). Importing the package also
registers the paper's tasks, ``eqsb3/BallChase-v0`` and ``eqsb3/Goalie-v0``.
"""

import eqsb3_envs  # noqa: F401  (registers eqsb3/BallChase-v0 and eqsb3/Goalie-v0)
from eqsb3.eq import EQ
from eqsb3.growth import Growth
from eqsb3.policies import RBFPolicy
from eqsb3.unification import UnificationCallback

__version__ = "0.1.0"
__all__ = ["EQ", "Growth", "RBFPolicy", "UnificationCallback", "__version__"]
