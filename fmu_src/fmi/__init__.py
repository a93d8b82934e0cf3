"""The standalone FMUs' FMI 2.0 and 3.0 layers over the C core (C sources; package data of
``crane_build``, which compiles them)."""
