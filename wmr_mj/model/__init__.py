"""The robot on paper: parameters, kinematics, feasible references, the reduced model and its linearisation.

- :mod:`~wmr_mj.model.params`: :class:`RobotParams` (Section IV) and the derived quantities;
- :mod:`~wmr_mj.model.kinematics`: eq. (16), twist and wheel rates, axle and S;
- :mod:`~wmr_mj.model.references`: kinematically feasible references of S (Section IV);
- :mod:`~wmr_mj.model.reduced_model`: eqs. (14)-(19), corrected and as printed;
- :mod:`~wmr_mj.model.scalar_model`: ``C_R`` of every reduced model and the slope torque in scalars (loops);
- :mod:`~wmr_mj.model.linearization`: eqs. (25)-(26) at the nominal points.

May import: :mod:`wmr_mj.errors`, numpy and scipy. Nothing else of ``wmr_mj``, no ``mujoco``.
"""

from wmr_mj.model.params import PAPER_PARAMS, RobotParams
from wmr_mj.model.reduced_model import VARIANTS, ReducedModel

__all__ = ["RobotParams", "PAPER_PARAMS", "ReducedModel", "VARIANTS"]
