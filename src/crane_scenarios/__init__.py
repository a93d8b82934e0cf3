"""Scenario runner: the paper's cases as TOML files, run through the FMU with fmpy; parameter
sweeps of the FMU on Dask (:func:`sweep`, :func:`sweep_table`, :func:`local_cluster`)."""
from .sweeps.api import local_cluster, sweep, sweep_table

__all__ = ["sweep", "sweep_table", "local_cluster"]
