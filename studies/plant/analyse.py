"""plant analysis: heat maps of the ramp error and ripple over the ThermalPlant's alpha x
gain and the PeltierPlant's S x C_core.

    thermoreg-study studies/plant/thermal.toml --out studies/plant/results-thermal
    thermoreg-study studies/plant/peltier.toml --out studies/plant/results-peltier
    python studies/plant/analyse.py
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm

HERE = Path(__file__).resolve().parent
METRICS = [("error_mean_30_50", "mean |T - T_set| (degC)"),
           ("error_max_30_50", "largest |T - T_set| (degC)"),
           ("ripple_rms_30_50", "ripple rms (degC)")]


def heat_maps(table, x, y, title, path, mark=None):
    ok = table[table["status"] == "ok"]
    xs, ys = np.sort(table[x].unique()), np.sort(table[y].unique())
    fig, axes = plt.subplots(1, len(METRICS), figsize=(4.2 * len(METRICS), 3.8))
    for ax, (m, label) in zip(axes, METRICS):
        grid = ok.pivot_table(index=y, columns=x, values=m).reindex(index=ys, columns=xs)
        data = grid.to_numpy()
        positive = data[np.isfinite(data) & (data > 0)]
        norm = LogNorm(positive.min(), positive.max()) if positive.size else None
        im = ax.imshow(data, origin="lower", aspect="auto", norm=norm, cmap="viridis")
        ax.set_xticks(range(len(xs)), [f"{v:.3g}" for v in xs], rotation=60, fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{v:.3g}" for v in ys], fontsize=7)
        ax.set_xlabel(x.split(".", 1)[1])
        ax.set_ylabel(y.split(".", 1)[1])
        ax.set_title(label, fontsize=9)
        if mark is not None:
            ax.plot(list(xs).index(mark[0]), list(ys).index(mark[1]), "r+", ms=12)
        fig.colorbar(im, ax=ax)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def describe(table, x, y):
    ok = table[table["status"] == "ok"]
    best = ok.loc[ok["error_mean_30_50"].idxmin()]
    worst = ok.loc[ok["error_mean_30_50"].idxmax()]
    return {
        "runs": int(len(table)), "failed": int((table["status"] != "ok").sum()),
        "best": {x: best[x], y: best[y], "error_mean_30_50": best["error_mean_30_50"],
                 "error_max_30_50": best["error_max_30_50"]},
        "worst": {x: worst[x], y: worst[y], "error_mean_30_50": worst["error_mean_30_50"],
                  "error_max_30_50": worst["error_max_30_50"]},
        "within_1_degC_mean": int((ok["error_mean_30_50"] < 1.0).sum()),
        "ripple_rms_max": float(ok["ripple_rms_30_50"].max()),
    }


def main(thermal=HERE / "results-thermal", peltier=HERE / "results-peltier"):
    summary = {}
    for folder, x, y, title, mark in (
        (Path(thermal), "plant.alpha", "plant.gain",
         "ThermalPlant, ramp, K = alpha/c tuned for alpha = 2, gain = 2 (+)", (2.0, 2.0)),
        (Path(peltier), "plant.S", "plant.C_core",
         "PeltierPlant, ramp, K = 0.9 (system file); + the default module", (0.05, 7.5)),
    ):
        if not (folder / "results.parquet").exists():
            continue
        table = pd.read_parquet(folder / "results.parquet")
        heat_maps(table, x, y, title, folder / "heat_maps.png", mark)
        summary[folder.name] = describe(table, x, y)
        nominal = table[(table[x] == mark[0]) & (table[y] == mark[1])]
        if len(nominal):
            summary[folder.name]["nominal"] = nominal[["error_mean_30_50", "error_max_30_50",
                                                       "ripple_rms_30_50"]].iloc[0].to_dict()
        (folder / "summary.json").write_text(json.dumps(summary[folder.name], indent=1,
                                                        default=float))
    print(json.dumps(summary, indent=1, default=float))
    return summary


if __name__ == "__main__":
    main(*sys.argv[1:])
