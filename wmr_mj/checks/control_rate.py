"""``wmr-mj control-rate``: how slow may the control loop run with a scenario's gains? (``docs/control-rate.md``)

``wmr-mj control-rate [SCENARIO]`` prints the table of one scenario (the study is
:mod:`wmr_mj.checks.control_rate_study`: the linear ZOH limit of the gains and closed-loop runs on
both engines at several control periods and physics steps; ``docs/control-rate.md`` holds it for the
paper's scenarios). ``python -m wmr_mj.checks.control_rate`` is the same command.
"""

from __future__ import annotations

import json
import sys

from wmr_mj.checks.command import number_list, positive_number, standalone_main
from wmr_mj.checks.control_rate_study import (STABLE_WHEEL_ERROR_RAD, TABLE_HEADER, format_row, linear_limit_s,
                                              run_at, study, zoh_spectral_radius)
from wmr_mj.errors import ConfigError

__all__ = ["add_arguments", "cmd_control_rate", "main", "zoh_spectral_radius", "linear_limit_s", "run_at", "study",
           "STABLE_WHEEL_ERROR_RAD", "format_row", "TABLE_HEADER"]


def add_arguments(p) -> None:
    """Arguments of ``wmr-mj control-rate``."""
    p.add_argument("scenario", nargs="?", default=None, help="scenario .toml or packaged name (default paper_circle)")
    p.add_argument("--duration", type=positive_number, default=10.0, metavar="S", help="simulated time per run [s]")
    p.add_argument("--periods-ms", default="0.5,1,1.3,1.4,1.5,2", metavar="LIST",
                   help="control periods to run [ms], comma-separated")
    p.add_argument("--timesteps-ms", default="0.25", metavar="LIST",
                   help="extra MuJoCo physics timesteps [ms], used where they divide the control period")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", default=[],
                   help="override a scenario key (TOML value); repeatable")


def cmd_control_rate(args) -> int:
    """Entry point of ``wmr-mj control-rate``."""
    from wmr_mj.output import ProgressBar, jsonable, progress_enabled

    from wmr_mj.scenario.overrides import scenario_from_args

    periods = [x * 1e-3 for x in number_list("--periods-ms", args.periods_ms, 0.0, 1000.0)]
    steps = [x * 1e-3 for x in number_list("--timesteps-ms", args.timesteps_ms, 0.0, 1000.0)]
    if args.duration > 1e4:
        raise ConfigError(f"--duration: at most 1e4 s, got {args.duration:g}")
    sc = scenario_from_args(args)
    res = study(sc, periods, steps, args.duration, progress=ProgressBar(f"control rate {sc.name}",
                                                                         progress_enabled(args)))
    if args.json:
        print(json.dumps(jsonable(res), indent=2))
        return 0
    T = res["linear_limit_s"]
    print(f"scenario {sc.name}: linear ZOH limit of the control period {T * 1e3:.4f} ms ({1 / T:.1f} Hz) "
          f"over {res['n_points']} nominal points")
    print(TABLE_HEADER)
    for r in res["rows"]:
        print(format_row(r))
    return 0


def main(argv=None) -> int:
    """``python -m wmr_mj.checks.control_rate``: the same as ``wmr-mj control-rate``."""
    return standalone_main("wmr-mj control-rate", __doc__.splitlines()[0], add_arguments, cmd_control_rate, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
