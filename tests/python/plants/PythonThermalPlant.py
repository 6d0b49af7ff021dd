"""PythonThermalPlant: the paper's thermal plant (eq. 1) written with pythonfmu, a plant FMU
that this project's export layer did not build.

Same equation and interface as the Rust ThermalPlant FMU (fmus/thermal-plant):
``dT/dt = alpha (T_amb - T) - gain V_out``, inputs ``V_out`` (V) and ``T_amb`` (degC), output ``T``
(degC), parameters ``alpha`` (1/s), ``gain`` (K/(s V)) and ``T_start`` (degC), with the same
defaults. With the inputs held over a step the solution is exact,
``T(h) = T + (T_eq - T) (1 - exp(-alpha h))``, ``T_eq = T_amb - gain V_out / alpha``, evaluated in
the same operation order as the Rust plant (``thermoreg::circuit::plant::advance_exact``, with
``expm1``), so both plants give the same bits for the same inputs.

pythonfmu 0.7.0 has no ``unit`` attribute on variables: the units are in the descriptions.

Built by tests/python/test_plant_swap.py with ``pythonfmu build -f PythonThermalPlant.py``.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PythonThermalPlant(Fmi2Slave):
    author = "thermoreg tests"
    description = (
        "Thermal plant of the spiking temperature regulator (eq. 1), written with pythonfmu: "
        "dT/dt = alpha (T_amb - T) - gain V_out, integrated exactly over each step"
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # Defaults of the Rust ThermalPlant (thermoreg::PlantParams::default, T_start 25 degC).
        self.alpha = 2.0
        self.gain = 2.0
        self.T_start = 25.0
        self.V_out = 0.0
        self.T_amb = 20.0
        self.T = self.T_start
        self.register_variable(
            Real("V_out", causality=Fmi2Causality.input, description="Amplifier output V_out [V]")
        )
        self.register_variable(
            Real("T_amb", causality=Fmi2Causality.input, description="Ambient temperature [degC]")
        )
        self.register_variable(
            Real("T", causality=Fmi2Causality.output, description="Plant (core) temperature [degC]")
        )
        for name, what in [
            ("alpha", "Heat exchange coefficient alpha [1/s]"),
            ("gain", "Actuator gain: A(V_out) = gain V_out [K/(s V)]"),
            ("T_start", "Temperature T at the start time [degC]"),
        ]:
            self.register_variable(
                Real(
                    name,
                    causality=Fmi2Causality.parameter,
                    variability=Fmi2Variability.fixed,
                    description=what,
                )
            )

    def exit_initialization_mode(self):
        # The parameters are final here; T starts at T_start, like ThermalPlant.
        if not (math.isfinite(self.alpha) and self.alpha > 0.0):
            raise ValueError(f"invalid parameter `alpha` = {self.alpha}: must be positive")
        self.T = self.T_start

    def do_step(self, current_time, step_size):
        t_eq = self.T_amb - self.gain * self.V_out / self.alpha
        self.T = self.T + (t_eq - self.T) * -math.expm1(-self.alpha * step_size)
        return True
