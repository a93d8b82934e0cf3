"""Building the project's FMUs (``python build_fmu.py`` runs :func:`crane_build.cli.main`).

- :mod:`crane_build.description`: every FMU's modelDescription, from the variable tables;
- :mod:`crane_build.standalone`: the standalone C FMUs (FMI 2.0 and 3.0, Linux and Windows),
  the core behind the FMI layers of ``fmu_src/fmi``, compiled with zig (:mod:`crane.toolchain`);
- :mod:`crane_build.controller`: the anti-sway controller's standalone FMUs, the same way;
- :mod:`crane_build.pythonfmu`: the crane's pythonfmu FMU, built from the slave in
  ``fmu_src/slaves``;
- :mod:`crane_build.sources`: where the FMUs' sources are, and the project's metadata.
"""
from .cli import BuildError, build, is_stale

__all__ = ["BuildError", "build", "is_stale"]
