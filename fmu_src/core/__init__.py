"""The crane's C model core (``crane.h`` is its API): package data of ``crane``, compiled by
``crane.native_build`` for Python and by ``crane_build`` into the standalone FMUs."""
