"""Analysing a comparison: divergence and summary (:mod:`.comparison`), metric
functions (:mod:`.metrics`), mechanisms (:mod:`.explain`), the convergence study
(:mod:`.converge`), the agreement baselines (:mod:`.baseline`) and the start/goal
evaluation (:mod:`.evaluate`)."""
