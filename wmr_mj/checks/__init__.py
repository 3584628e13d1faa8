"""Model-vs-physics checks and studies: structural, open loop, closed loop, contact study, control rate,
the ``compare`` command, the validation report, the speed benchmark, and :mod:`~wmr_mj.checks.docgen`
(generated documents: regenerate, ``--check``, README copies).

May import: :mod:`wmr_mj.engines`, :mod:`wmr_mj.design`, :mod:`wmr_mj.scenario`, :mod:`wmr_mj.plant`,
:mod:`wmr_mj.model`, :mod:`controllers`, :mod:`wmr_mj.output`, :mod:`wmr_mj.errors`; and
:mod:`wmr_mj.recording` (the report's figures). Never :mod:`wmr_mj.cli`.
"""
