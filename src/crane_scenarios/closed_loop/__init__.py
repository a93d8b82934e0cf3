"""The closed loop: crane FMU and controller FMU co-simulated (fmpy master, libcosim),
closed-loop scenarios and their report."""
