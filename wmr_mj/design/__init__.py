"""Controller design of a scenario (the SQS design and its certificates).

May import: :mod:`wmr_mj.scenario`, :mod:`wmr_mj.model`, :mod:`controllers`, :mod:`wmr_mj.errors`.
"""

from wmr_mj.design.nominal import build_reference, control_ticks, given_heading_check, nominal_times
from wmr_mj.design.report import DesignReport, design_for

__all__ = ["DesignReport", "design_for", "nominal_times", "build_reference", "control_ticks", "given_heading_check"]
