"""k-sweep analysis: best K for the mean and for the largest |T - T_set| on the ramp, against
K = alpha/c of the averaged model (paper section IV-B) and the paper's K = 0.9.

    thermoreg-study studies/k-sweep/spec.toml --out studies/k-sweep/results
    python studies/k-sweep/analyse.py            # figures and summary into the same folder
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import thermoreg
from thermoreg import studies

HERE = Path(__file__).resolve().parent


def main(out=HERE / "results"):
    out = Path(out)
    spec = studies.load_spec(HERE / "spec.toml")
    table = pd.read_parquet(out / "results.parquet")
    ok = table[table["status"] == "ok"].sort_values("regulator.K")
    if len(ok) != len(studies.expand(spec)):
        sys.exit(f"{out}: {len(ok)} of {len(studies.expand(spec))} runs ok: finish the study first")
    tuning = thermoreg.tune()
    k = ok["regulator.K"].to_numpy()
    mean = ok["error_mean_30_50"].to_numpy()
    largest = ok["error_max_30_50"].to_numpy()
    best_mean = float(k[np.argmin(mean)])
    best_max = float(k[np.argmin(largest)])

    # The two gains the sweep is compared with, run exactly (not read off the 0.25 grid), with
    # the study's own run function so the metrics are defined the same way.
    extra = {}
    for label, gain in (("K_tuned", tuning["K"]), ("K_paper", tuning["K_paper"])):
        row = studies.run_one(spec, -1, {"regulator.K": gain})
        extra[label] = {"K": gain, "error_mean_30_50": row["error_mean_30_50"],
                        "error_max_30_50": row["error_max_30_50"], "status": row["status"]}

    # The averaged model's prediction of the mean error (paper IV-B): at equilibrium with a
    # constant ambient, e* = (alpha - K c)/(alpha + c) d, d = T_amb - T_set. Over the window
    # 30..50 degC d runs linearly over [30 - T_set, 50 - T_set], so mean |e*| =
    # |alpha - K c|/(alpha + c) * mean |d|. It ignores the ramp's lag and the ripple.
    alpha, c, t_set = tuning["alpha"], tuning["c"], tuning["t_set"]
    d = np.linspace(30 - t_set, 50 - t_set, 2001)
    predicted = np.abs(alpha - k * c) / (alpha + c) * np.mean(np.abs(d))

    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(k, mean, "o-", ms=3, label="mean |T - T_set| (30 <= T_amb <= 50)")
    ax.plot(k, largest, "s-", ms=3, label="largest |T - T_set|")
    ax.plot(k, predicted, "--", color="grey", label="averaged model, equilibrium mean |e*|")
    ax.axvline(tuning["K"], color="C2", ls=":", label=f"K = alpha/c = {tuning['K']:.2f}")
    ax.axvline(tuning["K_paper"], color="C3", ls=":", label=f"paper K = {tuning['K_paper']}")
    ax.set_xlabel("feedforward gain K")
    ax.set_ylabel("|T - T_set| (degC)")
    ax.set_yscale("log")
    ax.set_title("Ramp 0 -> 80 degC in 800 s, model B, 1 ms")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "k_sweep.png", dpi=120)
    plt.close(fig)

    summary = {
        "runs": int(len(ok)),
        "t_set_nominal": spec.t_set_nominal,
        "c_per_s": c,
        "K_tuned": tuning["K"],
        "K_paper": tuning["K_paper"],
        "best_K_for_mean_error": best_mean,
        "best_mean_error": float(mean.min()),
        "best_K_for_largest_error": best_max,
        "best_largest_error": float(largest.min()),
        "at_K_tuned": extra["K_tuned"],
        "at_K_paper": extra["K_paper"],
        "at_K_0": {"error_mean_30_50": float(mean[0]), "error_max_30_50": float(largest[0])},
        "total_wall_time_s": float(table["wall_time"].sum()),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))
    return summary


if __name__ == "__main__":
    main(*sys.argv[1:])
