"""The paper's experiments and parameter sweeps, one job per module.

- ``runner``: one trial: ``simulate``, ``TrialResult``, ``run_trial``, ``run_live``.
- ``protocols``: the paper's section 5 trials (``protocol_scenarios``), row labels and
  published values.
- ``executors``: where trials run (this process, local processes, Dask): ``make_executor``.
- ``reproduce``: ``vfdrake reproduce``: every protocol trial into results.json, tables and
  figures.
- ``sweep``: ``vfdrake sweep``: scenario variants (grid, options, seeds) and their results.
- ``report``: results as Markdown (Tables I and II, a sweep's table).
- ``figures``: results as PNG figures (the paper's, a sweep's).
- ``outputs``: the output folder checked before any work, atomic file writes, safe file
  names.
"""
