"""Build every FMU of the project into dist/ (or --out DIR): ``python build_fmu.py [--out DIR]``.

A thin entry point: the build is the package ``crane_build`` (see its ``cli`` module); then
the closed loop of the FMUs just built as an SSP package, ``DIR/closed_loop.ssp``
(``crane_scenarios.closed_loop.ssp``: the build package may not import the studies).
"""
import argparse
import sys

from crane_build.cli import DEFAULT_OUT, main


def build_and_package(argv=None) -> int:
    status = main(argv)
    if status == 0:
        from crane_scenarios.closed_loop import ssp

        out = argparse.ArgumentParser(add_help=False)
        out.add_argument("--out", type=str, default=str(DEFAULT_OUT))
        print(ssp.shipped_archive(out.parse_known_args(argv)[0].out))
    return status


if __name__ == "__main__":
    sys.exit(build_and_package())
