"""A tiny pythonfmu slave for tests/test_c_host.py: it imports numpy (so the C host proves that
extension modules load), keeps a numpy state across steps, logs, and raises on request
(parameter fail_at >= 0: do_step at t >= fail_at logs a warning and raises ValueError)."""
import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status


class ProbeSlave(Fmi2Slave):
    author = "tests"
    description = "probe of the FMU binary"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.k = 2.0
        self.fail_at = -1.0
        self.y = 0.0
        self.x = np.zeros(2)
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("fail_at", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, t, h):
        if self.fail_at >= 0 and t >= self.fail_at - 1e-12:
            self.log("about to fail", Fmi2Status.warning)
            raise ValueError(f"probe failure at t={t:g}")
        a = np.array([[0.0, 1.0], [-self.k, 0.0]])
        self.x = self.x + h * (a @ self.x + np.array([0.0, self.u]))
        self.y = float(self.x[0])
        return True
