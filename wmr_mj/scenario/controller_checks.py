"""Checks across keys of ``[controller]`` and ``[sensors]`` (after the schema's checks).

Whether a user's class exists and meets the interface, and whether the chosen controller needs a pose
sensor, is checked when the run is set up (:mod:`wmr_mj.engines.controller_factory`).
"""

from __future__ import annotations

from wmr_mj.errors import ConfigError
from wmr_mj.scenario.controller_section import kind_form
from wmr_mj.scenario.sensors_section import EXTERNAL_ONLY_KEYS

__all__ = ["check_controller_and_sensors"]


def check_controller_and_sensors(sections: dict) -> None:
    """Raise :class:`ConfigError` (one line naming the key) when ``[controller]`` and ``[sensors]`` (validated
    models) disagree."""
    ctl, sen, sim = sections["controller"], sections["sensors"], sections["simulation"]
    if ctl.params is not None and kind_form(ctl.kind) == "shipped":
        raise ConfigError(f"controller.params: only for a user's controller ('module.path:ClassName' or "
                          f"'file:...:ClassName'); the parameters of {ctl.kind!r} are keys of "
                          f"[controller.{ctl.kind}]")
    if sen.pose != "external":
        for key in EXTERNAL_ONLY_KEYS:
            if getattr(sen, key) is not None:
                raise ConfigError(f"sensors.{key}: only for pose = 'external' (pose is {sen.pose!r})")
    rate = sen.pose_rate_hz
    if rate is not None and rate * sim.control_period_s > 1.0 + 1e-9:
        raise ConfigError(f"sensors.pose_rate_hz: must be at most the control rate "
                          f"{1.0 / sim.control_period_s:g} Hz, got {rate:g}")
