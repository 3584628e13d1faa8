"""Robustness campaigns: seeded Monte Carlo and grid studies over any scenario key, run serially or on
Dask, with results in Parquet, a generated report and a Rerun overview of every sample.

- :mod:`~wmr_mj.campaign.spec`: campaign files (``base``, ``[set]``, ``[campaign]``, ``[factors."KEY"]``);
- :mod:`~wmr_mj.campaign.sampling`: factor distributions and the scipy.stats.qmc designs;
- :mod:`~wmr_mj.campaign.plan`: the controller designed once on the nominal robot, each sample's plant
  and the nominal certificate on the sample's linearisations;
- :mod:`~wmr_mj.campaign.worker`: one batch of samples into rows (fast paths where they are exact);
- :mod:`~wmr_mj.campaign.store`: ``results.parquet``, ``campaign.toml``, ``summary.json``, provenance;
- :mod:`~wmr_mj.campaign.executor`: serial, embedded LocalCluster or an external Dask scheduler;
- :mod:`~wmr_mj.campaign.sweep`: the ``wmr-mj sweep`` command; :mod:`~wmr_mj.campaign.report`:
  ``wmr-mj sweep-report``; :mod:`~wmr_mj.campaign.viewer`: ``wmr-mj view``.

May import: :mod:`wmr_mj.checks`, :mod:`wmr_mj.recording`, :mod:`wmr_mj.engines` and below.
"""
