"""The paper's ramp (T_amb 0 -> 80 degC over 800 s) co-simulated by the master, `thermoreg
cosim`, through systems/thermoregulator.ssd (three FMUs: ambient ramp, regulator with the
tuned feedforward gain, thermal plant), and a plot of the core temperature T and the control
signal u.

    python3 examples/cosim_ramp.py [--system systems/thermoregulator-k-paper.ssd]
    # writes ramp.csv and ramp.png here
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from common import SYSTEMS, T_SET, cosim, moving_mean  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--system", default=SYSTEMS / "thermoregulator.ssd")
a = ap.parse_args()

r = cosim(a.system, "ramp.csv", "--step", 1e-3, "--output-interval", 0.1,
          "--algorithm", "gauss-seidel", "--vars", "ambient.T_amb,plant.T,regulator.u")
t, t_amb, core, u = r["time"], r["ambient.T_amb"], r["plant.T"], r["regulator.u"]
window = (t_amb >= 30) & (t_amb <= 50)
error = np.mean(np.abs(core[window] - T_SET))
print(f"mean |T - T_set| while 30 <= T_amb <= 50 degC: {error:.3f} degC; T(800 s) = {core[-1]:.2f}")

fig, ax = plt.subplots(2, 1, sharex=True, figsize=(8, 6), constrained_layout=True)
ax[0].plot(t, t_amb, color="0.6", label="T_amb")
ax[0].plot(t, core, label="T (core)")
ax[0].axhline(T_SET, color="gray", ls="--", lw=0.8, label=f"T_set = {T_SET} degC")
ax[0].axvspan(300, 500, color="0.93", label="30 <= T_amb <= 50")
ax[0].set_ylabel("degC")
ax[1].plot(t, u, color="0.8", lw=0.5, label="u (every 0.1 s)")
ax[1].plot(t, moving_mean(u, 50), label="u, 5 s moving mean")
ax[1].set_ylabel("V")
ax[1].set_xlabel("time (s)")
for x in ax:
    x.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
fig.savefig("ramp.png", dpi=100)
