"""Model-vs-physics checks and studies: structural, open loop, closed loop, contact study, control rate,
the ``compare`` command, the validation report, stress and certificates studies, the speed benchmark, and
:mod:`~wmr_mj.checks.parallel` (a study's independent runs on a process pool). Their results are typed
(:class:`~wmr_mj.checks.stress_report.StressStudy`, ...); the project's documents render them outside the
package (``docs/build``).

May import: :mod:`wmr_mj.engines`, :mod:`wmr_mj.design`, :mod:`wmr_mj.scenario`, :mod:`wmr_mj.plant`,
:mod:`wmr_mj.model`, :mod:`controllers`, :mod:`wmr_mj.output`, :mod:`wmr_mj.errors`; and
:mod:`wmr_mj.recording` (the report's figures). Never :mod:`wmr_mj.cli`.
"""
