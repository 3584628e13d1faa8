"""The ``[sensors]`` section: the pose sensor a controller may read (docs/controllers.md, "Pose sensing").

``pose = "none"`` (default: encoders only, as the paper's controller), ``"odometry"`` (dead reckoning from the
encoders on the robot, started at the true initial pose: it sees a start offset, never slip) or
``"external"`` (the plant's true pose of S, as from motion capture or a localisation system, sampled at
``pose_rate_hz``, with Gaussian noise on position and heading, arriving ``pose_latency_s`` late). The rate,
latency and noise keys belong to the external sensor only.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from wmr_mj.scenario.types import Int, NonNeg, Section, interval, open_low

__all__ = ["SensorsSection", "POSE_SOURCES", "EXTERNAL_ONLY_KEYS"]

POSE_SOURCES = ("none", "odometry", "external")
#: Keys that only the external pose sensor has.
EXTERNAL_ONLY_KEYS = ("pose_rate_hz", "pose_latency_s", "pose_position_noise_m", "pose_heading_noise_rad", "noise_seed")


class SensorsSection(Section):
    """``[sensors]``: what the controller can measure besides the encoders."""

    pose: Literal[POSE_SOURCES] = Field("none", description="pose estimate of S given to the controller: 'none', "
                                        "'odometry' (dead reckoning from the encoders) or 'external' (true pose, "
                                        "sampled, noisy, late)")
    pose_rate_hz: open_low(0.0, 1e6) | None = Field(None, description="external pose samples per second [Hz]; "
                                                    "default every control tick; at most the control rate")
    pose_latency_s: interval(0.0, 10.0) | None = Field(None, description="age of an external pose sample when it "
                                                       "arrives [s] (rounded up to whole control periods); default 0")
    pose_position_noise_m: NonNeg | None = Field(None, description="std of Gaussian noise on x and y of an external "
                                                 "pose sample [m]; default 0")
    pose_heading_noise_rad: NonNeg | None = Field(None, description="std of Gaussian noise on the heading of an "
                                                  "external pose sample [rad]; default 0")
    noise_seed: Int | None = Field(None, description="seed of the external pose noise; default 0")

    # the external sensor's keys are absent (None) unless given, so that giving one without pose = 'external'
    # is an error; these are their values in a run
    @property
    def latency_s(self) -> float:
        """Age of an external pose sample when it arrives [s]: ``pose_latency_s``, else 0."""
        return 0.0 if self.pose_latency_s is None else self.pose_latency_s

    @property
    def position_noise_m(self) -> float:
        """Std of the noise on x and y of an external pose sample [m]: ``pose_position_noise_m``, else 0."""
        return 0.0 if self.pose_position_noise_m is None else self.pose_position_noise_m

    @property
    def heading_noise_rad(self) -> float:
        """Std of the noise on the heading of an external pose sample [rad]: ``pose_heading_noise_rad``, else 0."""
        return 0.0 if self.pose_heading_noise_rad is None else self.pose_heading_noise_rad

    @property
    def seed(self) -> int:
        """Seed of the external pose noise: ``noise_seed``, else 0."""
        return 0 if self.noise_seed is None else self.noise_seed
