"""tolerance analysis: the distribution of T_set over the parts' tolerances, the sensitivity to
each part (averaged model, checked by finite differences of the averaged model and of the
closed loop's set point, closed_loop.py), and the ramp error of the closed-loop subset.

    thermoreg-study studies/tolerance/spec.toml --out studies/tolerance/results
    thermoreg-study studies/tolerance/closed-loop.toml --out studies/tolerance/results-closed-loop
    python studies/tolerance/analyse.py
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
from thermoreg.studies import sensitivity


HERE = Path(__file__).resolve().parent
#: Parts checked against closed-loop simulations: the largest few by their share of the
#: spread (R1, R9, R25, B, R2: 86 % of the variance), and C1, the largest capacitor, as a
#: part that barely moves T_set.
CLOSED_LOOP_TOP = 5


def main(out=HERE / "results", closed=HERE / "results-closed-loop"):
    out, closed = Path(out), Path(closed)
    spec = studies.load_spec(HERE / "spec.toml")
    table = pd.read_parquet(out / "results.parquet")
    ok = table[table["status"] == "ok"]
    t = ok["t_set"].to_numpy()
    nominal = thermoreg.set_point(studies.averaged_parameters(spec, {}))
    dist = {
        "samples": int(len(table)), "failed": int((table["status"] != "ok").sum()),
        "nominal": nominal["t_set"], "mean": float(t.mean()), "sd": float(t.std(ddof=1)),
        "p5": float(np.percentile(t, 5)), "p95": float(np.percentile(t, 95)),
        "min": float(t.min()), "max": float(t.max()),
        "gate_crossing_sd": float(ok["gate_crossing"].std(ddof=1)),
        "K_tuned_p5": float(np.percentile(ok["K_tuned"], 5)),
        "K_tuned_p95": float(np.percentile(ok["K_tuned"], 95)),
    }

    reg = sensitivity.regression(spec, table)
    reg["spread_degC"] = reg["degC_per_pct"].abs() * reg["tolerance_pct"]
    fd = sensitivity.finite_differences(spec).rename(columns={"degC_per_pct": "fd_averaged",
                                                              "step_pct": "fd_step_pct"})
    sens = reg.merge(fd, on="part")
    top = list(sens.sort_values("variance_share", ascending=False)["part"][:CLOSED_LOOP_TOP])
    checked = top + [p for p in ["regulator.C1"] if p not in top]
    cl = sensitivity.line_differences(spec, checked).rename(
        columns={"degC_per_pct": "fd_closed_loop", "se": "fd_closed_loop_se"})
    sens = sens.merge(cl[["part", "fd_closed_loop", "fd_closed_loop_se"]], on="part", how="left")
    sens = sens.sort_values("variance_share", ascending=False).reset_index(drop=True)
    sens.to_csv(out / "sensitivity.csv", index=False)

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.hist(t, bins=50, color="C0", alpha=0.8)
    for q, ls in ((dist["p5"], ":"), (dist["p95"], ":"), (dist["mean"], "-")):
        ax.axvline(q, color="k", ls=ls, lw=1)
    ax.set_xlabel("T_set of the sample (degC, averaged model)")
    ax.set_ylabel("samples")
    ax.set_title(f"{len(t)} samples: mean {dist['mean']:.3f}, sd {dist['sd']:.3f} degC; "
                 f"5-95 % {dist['p5']:.2f}..{dist['p95']:.2f}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "t_set_histogram.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 5))
    names = [p.split(".", 1)[1] for p in sens["part"]]
    y = np.arange(len(names))
    ax.barh(y - 0.2, sens["degC_per_pct"], height=0.4, label="regression over the samples")
    ax.barh(y + 0.2, sens["fd_averaged"], height=0.4, label="finite difference, averaged model")
    has = sens["fd_closed_loop"].notna()
    ax.errorbar(sens["fd_closed_loop"][has], y[has], xerr=2 * sens["fd_closed_loop_se"][has],
                fmt="kD", ms=4, label="finite difference, closed loop (+-2 se)")
    ax.set_yticks(y, names)
    ax.invert_yaxis()
    ax.set_xlabel("dT_set per +1 % of the part (degC)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "sensitivity.png", dpi=120)
    plt.close(fig)

    summary = {"t_set": dist, "regression_r_squared": reg.attrs["r_squared"],
               "regression_residual_sd": reg.attrs["residual_sd"],
               "sensitivity": sens.to_dict(orient="records")}
    if (closed / "results.parquet").exists():
        c = pd.read_parquet(closed / "results.parquet")
        cok = c[c["status"] == "ok"]
        offset = cok["t_set"] - nominal["t_set"]
        summary["closed_loop"] = {
            "samples": int(len(c)), "failed": int((c["status"] != "ok").sum()),
            "error_mean_30_50_median": float(cok["error_mean_30_50"].median()),
            "error_mean_30_50_max": float(cok["error_mean_30_50"].max()),
            "error_max_30_50_median": float(cok["error_max_30_50"].median()),
            "error_max_30_50_max": float(cok["error_max_30_50"].max()),
            "offset_from_nominal_sd": float(offset.std(ddof=1)),
        }
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.scatter(offset, cok["error_mean_30_50"], s=12, label="mean |T - own T_set|")
        ax.scatter(offset, cok["error_max_30_50"], s=12, label="largest |T - own T_set|")
        ax.set_xlabel("sample's T_set - nominal T_set (degC)")
        ax.set_ylabel("ramp error, 30 <= T_amb <= 50 (degC)")
        ax.set_yscale("log")
        ax.legend(fontsize=8)
        ax.set_title(f"{len(cok)} samples on the ramp, K = alpha/c of the nominal parts", fontsize=9)
        fig.tight_layout()
        fig.savefig(out / "closed_loop_errors.png", dpi=120)
        plt.close(fig)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    pd.set_option("display.width", 200)
    print(json.dumps(dist, indent=1))
    print(sens.to_string())
    print(json.dumps(summary.get("closed_loop"), indent=1))
    return summary


if __name__ == "__main__":
    main(*sys.argv[1:])
