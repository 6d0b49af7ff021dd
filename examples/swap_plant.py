"""Swapping the plant: the same regulator (the paper's K = 0.9) drives ThermalPlant and then
PeltierPlant, a plant of another structure (a core, a Peltier module and a heat sink), and
the only change to the system file is the plant component's `source`. This script makes that
edit itself, from systems/thermoregulator-k-paper.ssd, and runs both systems with the master.
(systems/thermoregulator-peltier.ssd is the same edit, plus the heat sink's start value.)
The tuned K of systems/thermoregulator.ssd belongs to ThermalPlant; on this stiffer plant it
over-compensates, so both runs keep the paper's 0.9.

    python3 examples/swap_plant.py      # writes peltier.ssd, thermal.csv, peltier.csv, swap.png
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from common import SYSTEMS, T_SET, cosim  # noqa: E402

base = SYSTEMS / "thermoregulator-k-paper.ssd"
text = base.read_text()
# The FMU sources are found by file name in the master's fmu-dir, so the relative paths of
# the original may stay.
swapped = text.replace('source="../target/fmu/ThermalPlant.fmu"',
                       'source="../target/fmu/PeltierPlant.fmu"')
assert swapped != text
with open("peltier.ssd", "w") as f:
    f.write(swapped)

args = ("--step", 1e-3, "--output-interval", 0.1, "--vars", "ambient.T_amb,plant.T")
runs = {"ThermalPlant": cosim(base, "thermal.csv", *args),
        "PeltierPlant": cosim("peltier.ssd", "peltier.csv", *args)}

fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
t_amb = runs["ThermalPlant"]["ambient.T_amb"]
ax.plot(runs["ThermalPlant"]["time"], t_amb, color="0.6", label="T_amb")
for name, r in runs.items():
    window = (r["ambient.T_amb"] >= 20) & (r["ambient.T_amb"] <= 60)
    error = np.mean(np.abs(r["plant.T"][window] - T_SET))
    print(f"{name}: mean |T - T_set| while 20 <= T_amb <= 60 degC: {error:.3f} degC")
    ax.plot(r["time"], r["plant.T"], label=f"T, {name} (mean error {error:.2f} degC)")
ax.axhline(T_SET, color="gray", ls="--", lw=0.8, label=f"T_set = {T_SET} degC")
ax.set_xlabel("time (s)")
ax.set_ylabel("degC")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
fig.savefig("swap.png", dpi=100)
