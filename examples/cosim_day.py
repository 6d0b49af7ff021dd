"""A day of ambient temperature from a CSV: systems/thermoregulator-day.ssd has no ambient
FMU, its T_amb is an input of the system that the master reads with `--input` from
systems/ambient-day.csv (a SYNTHETIC hot summer day, 28 -> 45 degC, not measured data; see
systems/ambient-day.py). The regulator holds the core at T_set all day while the ambient
crosses it in the afternoon. 86400 s at a 10 ms step: about 10 s.

    python3 examples/cosim_day.py [--input MY_DAY.csv]    # writes day.csv and day.png here
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from common import SYSTEMS, T_SET, cosim  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--input", default=SYSTEMS / "ambient-day.csv",
                help="CSV with columns time (s) and T_amb (degC)")
a = ap.parse_args()

r = cosim(SYSTEMS / "thermoregulator-day.ssd", "day.csv", "--input", a.input, "--step", 0.01,
          "--output-interval", 60, "--vars", "regulator.T_amb,plant.T")
hours = r["time"] / 3600
settled = r["time"] >= 600  # after the first 10 minutes
error = np.abs(r["plant.T"] - T_SET)[settled]
print(f"after 10 min: mean |T - T_set| = {error.mean():.3f} degC, largest {error.max():.2f} degC")

fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
ax.plot(hours, r["regulator.T_amb"], color="0.6", label="T_amb (input CSV, synthetic)")
ax.plot(hours, r["plant.T"], label="T (core)")
ax.axhline(T_SET, color="gray", ls="--", lw=0.8, label=f"T_set = {T_SET} degC")
ax.set_xlabel("time of day (h)")
ax.set_ylabel("degC")
ax.set_xticks(range(0, 25, 3))
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
fig.savefig("day.png", dpi=100)
