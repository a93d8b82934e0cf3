"""Scenario runner: the paper's cases as TOML files, run through the FMU with fmpy."""
