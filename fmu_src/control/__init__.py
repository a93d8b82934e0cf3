"""The anti-sway controller's C library (``control.h`` is its API): package data of
``crane``, compiled by ``crane.native_control`` for Python and by ``crane_build`` into the
standalone controller FMUs."""
