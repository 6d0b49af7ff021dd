#!/usr/bin/env python3
"""Writes systems/ambient-day.csv: one day of ambient temperature, the top-level input of
systems/thermoregulator-day.ssd (`thermoreg cosim ... --input systems/ambient-day.csv`).

SYNTHETIC, NOT MEASURED DATA. The profile is a model of a clear, hot summer day in a desert
climate, made with the diurnal air-temperature model of Parton and Logan (1981, "A model for
diurnal variation in soil and air temperature", Agricultural Meteorology 23, 205-216), with
their coefficients for air temperature at 150 cm (a = 1.86 h, b = 2.20, c = -0.17 h):

- day (from sunrise + c to sunset): T = T_min + (T_max - T_min) sin(pi m / (Y + 2a)), m the
  hours since sunrise + c, Y the day length;
- night (sunset to the next sunrise + c): an exponential decay from the sunset temperature
  T_ss towards T_min, T = T_min + (T_ss - T_min) (exp(-b n / Z) - exp(-b)) / (1 - exp(-b)),
  n the hours since sunset, Z the night length. The "- exp(-b)" terms are this file's change
  to the published form: they make the decay end at T_min exactly, so that the day is
  continuous at sunrise; the day repeats (midnight is on the previous night's decay).

Values: sunrise 05:30, sunset 19:30 (a 14 h day), T_min = 28 degC, T_max = 45 degC (a hot day:
the ambient rises above the regulator's T_set = 39.8 degC in the afternoon). One row every
10 minutes from 00:00 to 24:00, rounded to 0.1 degC as a weather station reports. Time is in
seconds since midnight, the master's time.

    python3 systems/ambient-day.py    # rewrites systems/ambient-day.csv
"""

import math
import pathlib

SUNRISE, SUNSET = 5.5, 19.5  # h
T_MIN, T_MAX = 28.0, 45.0  # degC
A, B, C = 1.86, 2.20, -0.17  # Parton and Logan (1981), air at 150 cm
ROW_S = 600  # s between rows


def t_amb(hour):
    """Ambient temperature (degC) at `hour` (0 <= hour <= 24) of the repeating day."""
    day = SUNSET - SUNRISE
    night = 24.0 - day

    def daytime(h):
        return T_MIN + (T_MAX - T_MIN) * math.sin(math.pi * (h - SUNRISE - C) / (day + 2 * A))

    if SUNRISE + C <= hour <= SUNSET:
        return daytime(hour)
    n = hour - SUNSET if hour > SUNSET else hour + 24.0 - SUNSET
    n = min(n, night + C)  # the decay reaches T_min at sunrise + c
    t_ss = daytime(SUNSET)
    z = night + C
    return T_MIN + (t_ss - T_MIN) * (math.exp(-B * n / z) - math.exp(-B)) / (1 - math.exp(-B))


def main():
    out = pathlib.Path(__file__).resolve().parent / "ambient-day.csv"
    rows = ["time,T_amb"]
    for k in range(24 * 3600 // ROW_S + 1):
        s = k * ROW_S
        rows.append(f"{s},{t_amb(s / 3600):.1f}")
    out.write_text("\n".join(rows) + "\n")
    print(f"wrote {out} ({len(rows) - 1} rows)")


if __name__ == "__main__":
    main()
