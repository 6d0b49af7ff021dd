"""A plant FMU written in Python with pythonfmu, for the master's test
`a_pythonfmu_plant_replaces_the_rust_plant`: the same equation as ThermalPlant (paper eq. 1,
dT/dt = alpha (T_amb - T) - gain V_out), integrated exactly over each step with the inputs
held, so the system with it must give the Rust plant's result to rounding."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Real, Fmi2Variability
import math

class PyPlant(Fmi2Slave):
    author = "test"
    description = "dT/dt = alpha (T_amb - T) - gain V_out, exact over a step (pythonfmu)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.V_out = 0.0
        self.T_amb = 20.0
        self.T = 20.0
        self.alpha = 2.0
        self.gain = 2.0
        self.T_start = 25.0
        self.register_variable(Real("V_out", causality=Fmi2Causality.input))
        self.register_variable(Real("T_amb", causality=Fmi2Causality.input))
        self.register_variable(Real("T", causality=Fmi2Causality.output))
        self.register_variable(Real("alpha", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("T_start", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))

    def exit_initialization_mode(self):
        self.T = self.T_start

    def do_step(self, t, h):
        eq = self.T_amb - self.gain * self.V_out / self.alpha
        self.T = eq + (self.T - eq) * math.exp(-self.alpha * h)
        return True
