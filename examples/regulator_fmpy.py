"""The SpikingRegulator FMU alone, simulated with fmpy: the core temperature input T_core
rises from 30 to 50 degC over 40 s (T_amb held at 20 degC, feedback only). The warm neuron 1
speeds up and the cold neuron 2 slows down; their spike rates cross at T_set. The control
signal u (the feedback buffer's voltage minus V_A/2) follows the difference of the rates;
its 1 s mean changes sign just above T_set, after a dip where the two spike trains lock in
phase (docs/ripple.md).

    python3 examples/regulator_fmpy.py      # writes regulator.csv and regulator.png here
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.util import write_csv  # noqa: E402

from common import T_SET, fmu_dir, moving_mean  # noqa: E402

fmu = fmu_dir() / "SpikingRegulator.fmu"
md = read_model_description(fmu)
print(f"{md.modelName} {md.version} ({md.license}), {md.generationTool}, "
      f"generated {md.generationDateAndTime}")

# fmpy's input table: interpolated linearly between the rows.
inputs = np.array([(0.0, 30.0, 20.0), (40.0, 50.0, 20.0)],
                  dtype=[("time", float), ("T_core", float), ("T_amb", float)])
r = simulate_fmu(fmu, stop_time=40.0, step_size=1e-3, output_interval=1e-3, input=inputs,
                 start_values={"feedforward": False},
                 output=["T_core", "u", "V_out", "f1", "f2"])
write_csv("regulator.csv", r)

t = r["time"]
u_mean = moving_mean(r["u"], 1000)  # over 1 s: u switches at the spike rate (30..60 Hz)
fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 7), constrained_layout=True)
ax[0].plot(t, r["T_core"], label="T_core (input)")
ax[0].axhline(T_SET, color="gray", ls="--", label=f"T_set = {T_SET} degC")
ax[0].set_ylabel("degC")
ax[1].plot(t, r["u"], color="0.8", lw=0.5, label="u")
ax[1].plot(t, u_mean, label="u, 1 s moving mean")
ax[1].axhline(0.0, color="gray", lw=0.5)
ax[1].set_ylabel("V")
ax[2].plot(t, r["f1"], label="f1 (warm neuron)")
ax[2].plot(t, r["f2"], label="f2 (cold neuron)")
ax[2].set_ylabel("Hz")
ax[2].set_xlabel("time (s)")
for a in ax:
    a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
fig.savefig("regulator.png", dpi=100)
after = t > 1.0  # after the first spikes
rates = r["T_core"][np.argmax((r["f1"] > r["f2"]) & after)]
sign = r["T_core"][np.argmax((u_mean > 0) & after)]
print(f"f1 = f2 at T_core = {rates:.2f} degC (T_set = {T_SET} degC); "
      f"the 1 s mean of u turns positive at T_core = {sign:.2f} degC")
