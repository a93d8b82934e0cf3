"""Build every FMU of the project into dist/ (or --out DIR): ``python build_fmu.py [--out DIR]``.

A thin entry point: the build is the package ``crane_build`` (see its ``cli`` module).
"""
import sys

from crane_build.cli import main

if __name__ == "__main__":
    sys.exit(main())
