"""The pythonfmu slaves (package data of ``crane_build``, which builds them into FMUs; never
imported from here)."""
