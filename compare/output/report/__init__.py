"""`twofinger report`: regenerate ``reports/`` from runs of every built-in scenario and
comparison mode — per scenario a markdown page with plots (the paper's figures with
MuJoCo overlaid, the error series) and the divergence table with its causes, an
index page, and the reproduction report of the paper's figures.

The modules: :mod:`.comparisons` writes the scenario pages and the index
(:func:`.comparisons.write_reports`), a comparison's section of its page being
:mod:`.sections`'; :mod:`.sweeps` the sweeps page; :mod:`.converge` a convergence
study's page (`twofinger converge`); :mod:`.figures` the figures they draw.
"""
