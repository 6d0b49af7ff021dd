"""A parameter sweep with the Python package: the feedforward gain K of the paper's ramp on a
coarse grid, run on a Dask LocalCluster of two worker processes (`--in-process` runs them one
by one instead), and a plot of the mean and largest |T - T_set| while 30 <= T_amb <= 50 degC
against K. The full study, K = 0 .. 12 in steps of 0.25, is studies/k-sweep/spec.toml.

Needs the package: `pip install ./python` (python/run_tests.sh makes a venv that has it).

    python examples/sweep_k.py [--in-process]
    # writes sweep.toml, sweep/ (the Parquet table) and sweep.png here
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import thermoreg  # noqa: E402
from thermoreg.studies import load_spec, run_study  # noqa: E402


def main():
    # Dask's worker processes import this file again: the work runs only under __main__.
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--in-process", action="store_true", help="no Dask: the runs one by one here")
    a = ap.parse_args()

    # The ramp reaches T_amb = 50 degC at 500 s, so 520 s covers the window of the metrics.
    Path("sweep.toml").write_text("""
name = "k-sweep-example"
description = "Ramp 0 -> 80 degC, K = 0 .. 8 in steps of 2"

[run]
system = "thermoregulator"
stop = 520.0
step = 0.001
algorithm = "jacobi"
output_interval = 0.01

[run.set]
"regulator.feedforward" = true

[parameters."regulator.K"]
grid = { start = 0.0, stop = 8.0, step = 2.0 }

[metrics]
compute = ["error_mean_30_50", "error_max_30_50", "T_end"]
t_set = "nominal"
""")
    spec = load_spec("sweep.toml")
    result = run_study(spec, "sweep", in_process=a.in_process, workers=None if a.in_process else 2,
                       progress=False)
    table = result.table.sort_values("regulator.K")
    print(table[["regulator.K", "error_mean_30_50", "error_max_30_50", "status"]].to_string(index=False))
    best = table.loc[table["error_mean_30_50"].idxmin()]
    tuned = thermoreg.tune()
    print(f"best K on this grid for the mean error: {best['regulator.K']:g} "
          f"({best['error_mean_30_50']:.3f} degC); averaged model: K = alpha/c = {tuned['K']:.3f}")

    fig, ax = plt.subplots(figsize=(6, 3.5), constrained_layout=True)
    ax.plot(table["regulator.K"], table["error_mean_30_50"], "o-", label="mean |T - T_set|")
    ax.plot(table["regulator.K"], table["error_max_30_50"], "s--", label="largest |T - T_set|")
    ax.axvline(tuned['K'], color="grey", lw=0.8, label=f"alpha/c = {tuned['K']:.2f}")
    ax.set_xlabel("K")
    ax.set_ylabel("error for 30 <= T_amb <= 50 [degC]")
    ax.legend(loc="upper right")
    fig.savefig("sweep.png", dpi=120)


if __name__ == "__main__":
    main()
