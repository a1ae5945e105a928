"""Scenarios, comparison runs, divergence metrics, recordings, reports and the CLI.

The only package that does I/O (and, later, the only one that imports rerun).
"""
