"""The comparison of the analytic model with MuJoCo: scenarios, runs, divergence,
recordings, reports and the ``twofinger`` CLI (docs/architecture.md).

- :mod:`compare.schema` — every table column, divergence signal, tolerance, contact-mode
  code and summary key, defined once;
- :mod:`compare.run` — scenario loading, the comparison-mode registry, the analytic and
  MuJoCo runs;
- :mod:`compare.analyse` — divergence, metrics, mechanisms, the convergence study and
  the agreement baselines;
- :mod:`compare.output` — the Rerun recording (the only package that imports rerun),
  reports, plots and the reproduction of the paper's figures;
- :mod:`compare.io` — atomic writes and provenance; :mod:`compare.cli` — the command.

The only package that does file or console I/O.  The Python entry points:
``compare.run.scenario.load(name_or_path)``,
``compare.analyse.comparison.compare(scenario, mode)`` and
``compare.analyse.sweep.sweep(spec_or_path) -> table``.
"""
