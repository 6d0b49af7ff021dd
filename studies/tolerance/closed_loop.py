"""The closed loop's set point, measured as the same quantity as the averaged model's T_set.

The averaged model's T_set is the zero of the straight line through u~(T), the regulator's
mean output at constant core temperature, over the 7 levels within 3 degC of the crossing
(src/averaged.rs, t_set). Its closed-loop counterpart is the zero of the loop's equilibrium
line: with the ambient held at T_amb and feedback only (K = 0), the loop's mean core
temperature T settles at T_set + alpha/(alpha + c) (T_amb - T_set) (paper section IV-A), so

    g(T_amb) = T - T_amb = -c/(alpha + c) (T_amb - T_set),

a line of slope -0.14 through zero at T_set. This module fits that line to closed-loop runs
(sensitivity.closed_loop_t: the FMUs through the master) at T_amb = T_set + x for the offsets
in OFFSETS, and reads T_set off its zero.

Why not a root search on g, as sensitivity.closed_loop_set_point does: within 0.2..0.3 degC
of T_set the loop locks (with C1 = C2, so that the warm and cold neurons' rates match at the
gate crossing). The core is then held at the gate crossing V_G1 = V_G2 (eqs. gate1, gate2)
for every T_amb in the band, to 1e-5 degC, with the warm and cold neurons spiking
alternately, so there g = T_gate - T_amb has slope -1; at the band's edges the unlocked
branches cross zero once more, about 0.4 degC from the gate crossing. g has three roots. For a
part moved by +-5 % (the set point moves by 1.1..1.3 degC, beyond the band) a root search
started at the nominal T_set found the lock's root on one side and an edge's, 0.37..0.41 degC
from the middle, on the other: the central difference shrank by 0.036..0.043 degC per %, the
15..18 % the study once reported (studies/README.md, "tolerance", has the numbers). The
offsets here leave the band out, so the line is the loop's own equilibrium where it does not
lock, the quantity the averaged model describes.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

import thermoreg
from thermoreg.studies import averaged_parameters
from thermoreg.studies.sensitivity import closed_loop_t

#: Offsets x = T_amb - T_set (degC) of the closed-loop runs whose line gives the set point:
#: 1 to 3 degC on each side, symmetric so that a bend of g that is even in x does not move
#: the zero to first order. The inner edge leaves out the lock band (|x| <= 0.2 on a 0.1 degC
#: grid) and the bend of the unlocked branches towards zero next to it (0.024..0.027 degC
#: nearer zero than the line at |x| = 0.6, within the runs' scatter of 0.01 degC from
#: |x| = 0.9 on); the outer edge keeps to the 7 levels (+-3 degC) of the averaged model's line.
OFFSETS = np.r_[-np.arange(3.0, 0.99, -0.25), np.arange(1.0, 3.01, 0.25)]

#: Relative step of the closed-loop central differences, the averaged model's (+-5 %,
#: sensitivity.AVERAGED_STEP), so both are secants over the same span.
STEP = 0.05


def equilibrium_line(values: dict, centre: float, offsets=OFFSETS, **kwargs) -> dict:
    """Fits g(T_amb) = T - T_amb = a + b (T_amb - centre) to feedback-only closed-loop runs at
    T_amb = centre + offsets, for the parts `values` (COMPONENT.VARIABLE -> value). Returns
    the zero centre - a/b, its standard error (from the residuals, through the delta method),
    the slope b, the residual sd and the points."""
    x = np.asarray(offsets, dtype=float)
    g = np.array([closed_loop_t(values, centre + xi, **kwargs) - (centre + xi) for xi in x])
    design = np.column_stack([np.ones_like(x), x])
    (a, b), *_ = np.linalg.lstsq(design, g, rcond=None)
    residual = g - design @ np.array([a, b])
    s2 = float(residual @ residual) / (len(x) - 2)
    cov = s2 * np.linalg.inv(design.T @ design)
    grad = np.array([-1.0 / b, a / b**2])
    return {"t_set": centre - a / b, "se": math.sqrt(float(grad @ cov @ grad)), "slope": b,
            "residual_sd": math.sqrt(s2), "t_amb": centre + x, "g": g}


def averaged_t_set(spec, values: dict) -> float:
    """The averaged model's T_set for the parts `values` (thermoreg.set_point)."""
    return thermoreg.set_point(averaged_parameters(spec, values))["t_set"]


def line_differences(spec, names, rel_step=STEP, **kwargs) -> pd.DataFrame:
    """Central differences of the closed loop's set point (equilibrium_line), degC per +1 %,
    each part moved by +-`rel_step` alone. Each line is centred on the averaged T_set of the
    same parts, so that the offsets leave out that part combination's lock band; the zero is
    the closed loop's (a centre off by d moves nothing but which points are used, as long as
    d is well inside the 0.6 degC margin)."""
    by_name = {p.name: p for p in spec.parameters}
    rows = []
    for name in names:
        p = by_name[name]
        ends = {}
        for sign in (+1, -1):
            values = {name: p.nominal * (1 + sign * rel_step)}
            ends[sign] = equilibrium_line(values, averaged_t_set(spec, values), **kwargs)
        span = 2 * 100 * rel_step
        rows.append({
            "part": name, "step_pct": 100 * rel_step,
            "degC_per_pct": (ends[1]["t_set"] - ends[-1]["t_set"]) / span,
            "se": math.hypot(ends[1]["se"], ends[-1]["se"]) / span,
            "slope": 0.5 * (ends[1]["slope"] + ends[-1]["slope"]),
            "residual_sd": max(ends[1]["residual_sd"], ends[-1]["residual_sd"]),
        })
    return pd.DataFrame(rows)


def thermistor_shift(t_c: float, b: float, ratio: float) -> float:
    """How far (degC) every temperature-dependent quantity of the regulator moves when R25 is
    multiplied by `ratio`: the beta model R_NTC = R25 exp(B (1/T - 1/T_ref)) (DESIGN.md 3.1)
    gives the same resistance at T' with 1/T' = 1/T + ln(ratio)/B, so a loop whose parts see
    the temperature only through R_NTC(T) is the nominal loop moved by T' - T, whatever its
    dynamics (lock band included)."""
    t_k = t_c + 273.15
    return 1.0 / (1.0 / t_k - math.log(ratio) / b) - t_k


def ramp_mean_t(values: dict, window=(30.0, 50.0), step: float = 0.001) -> float:
    """Mean core temperature over `window` of T_amb on the paper's ramp (model B, with the
    feedforward gain of the system file, K = alpha/c of the nominal parts): with
    K c = alpha the equilibrium is T = T_set for every T_amb (paper section IV-B), so this
    mean moves with T_set, as long as a part's change of c leaves K c close to alpha."""
    overrides = {"regulator.model": 1}
    overrides.update(values)
    r = thermoreg.cosim("thermoregulator", 800.0, step, set=overrides,
                        vars=["ambient.T_amb", "plant.T"], output_interval=0.01)
    t_amb = r["ambient.T_amb"]
    inside = (t_amb >= window[0]) & (t_amb <= window[1])
    return float(np.mean(r["plant.T"][inside]))


def main(out):
    """The evidence of studies/README.md ("tolerance", closed loop): g(T_amb) of the nominal
    loop and of R25 + 5 % (moved back by thermistor_shift), the old root search's roots, the
    line's differences, the lock temperature's and the ramp's. Writes
    `out`/closed_loop_set_point.json and `out`/closed_loop_g.png. About 270 closed-loop runs,
    2 minutes on one core."""
    import json
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from thermoreg import studies
    from thermoreg.studies import sensitivity

    out = Path(out)
    here = Path(__file__).resolve().parent
    spec = studies.load_spec(here / "spec.toml")
    by_name = {p.name: p for p in spec.parameters}
    nominal = thermoreg.set_point(averaged_parameters(spec, {}))
    t_set, gate = nominal["t_set"], nominal["gate_crossing"]
    b = by_name["regulator.B"].nominal
    r25 = by_name["regulator.R25"]
    shift = thermistor_shift(gate, b, 1 + STEP)
    x = np.round(np.arange(-3.0, 3.001, 0.1), 10)
    g_nom = [closed_loop_t({}, t_set + xi) - (t_set + xi) for xi in x]
    moved = {r25.name: r25.nominal * (1 + STEP)}
    g_r25 = [closed_loop_t(moved, t_set + shift + xi) - (t_set + shift + xi) for xi in x]
    lock = closed_loop_t({}, t_set)
    result = {
        "t_set_averaged": t_set, "gate_crossing": gate, "lock_temperature": lock,
        "r25_shift_5pct": shift,
        "scan": {"x": x.tolist(), "g_nominal": g_nom, "g_r25_plus_5pct_moved_back": g_r25},
        "scan_r25_max_difference": float(np.max(np.abs(np.subtract(g_nom, g_r25)))),
    }
    top = ["regulator.R1", "regulator.R9", "regulator.R25"]
    roots = {}
    for name in top:
        p = by_name[name]
        for sign in (+1, -1):
            values = {name: p.nominal * (1 + sign * STEP)}
            found = sensitivity.closed_loop_set_point(values, t_set)
            centre = averaged_t_set(spec, values)
            roots[f"{name} {sign * 100 * STEP:+.0f} %"] = {
                "root": found["t_set"], "last_step": found["last_step"],
                "averaged_t_set": centre, "root_minus_averaged": found["t_set"] - centre}
    result["root_search"] = roots
    lines = line_differences(spec, top + ["regulator.B", "regulator.R2", "regulator.C1"])
    result["line_differences"] = lines.to_dict(orient="records")
    # Inside the band the loop holds the lock temperature; compare its differences with the
    # gate crossing's (the averaged model's analytic set point, src/averaged.rs).
    locks = {}
    for name in top + ["regulator.B", "regulator.R2"]:
        p = by_name[name]
        ends = {}
        for sign in (+1, -1):
            values = {name: p.nominal * (1 + sign * STEP)}
            point = thermoreg.set_point(averaged_parameters(spec, values))
            ends[sign] = (closed_loop_t(values, point["t_set"]), point["gate_crossing"])
        locks[name] = {"lock": (ends[1][0] - ends[-1][0]) / (200 * STEP),
                       "gate_crossing": (ends[1][1] - ends[-1][1]) / (200 * STEP)}
    result["lock_differences_degC_per_pct"] = locks
    # The lock needs the warm and cold neurons' rates to match at the gate crossing, i.e.
    # C1 = C2: g near T_set with C1 + 5 %.
    c1 = by_name["regulator.C1"]
    moved = {c1.name: c1.nominal * (1 + STEP)}
    near = np.round(np.arange(-0.5, 0.501, 0.1), 10)
    result["scan_c1_plus_5pct"] = {
        "x": near.tolist(),
        "g": [closed_loop_t(moved, t_set + xi) - (t_set + xi) for xi in near]}
    result["r25_exact_degC_per_pct"] = (thermistor_shift(gate, b, 1 + STEP)
                                        - thermistor_shift(gate, b, 1 - STEP)) / (200 * STEP)
    ramp = {}
    for name in top + ["regulator.C1"]:
        p = by_name[name]
        hi = ramp_mean_t({name: p.nominal * (1 + STEP)})
        lo = ramp_mean_t({name: p.nominal * (1 - STEP)})
        ramp[name] = (hi - lo) / (200 * STEP)
    result["ramp_feedforward_degC_per_pct"] = ramp
    (out / "closed_loop_set_point.json").write_text(json.dumps(result, indent=1, default=float))

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(x, g_nom, "o-", ms=3, label="nominal parts")
    ax.plot(x, g_r25, "x", ms=5, label=f"R25 + 5 %, T_amb moved back by {shift:.3f} degC")
    slope = -nominal["c"] / (nominal["alpha"] + nominal["c"])
    ax.plot(x, slope * x, "k--", lw=1,
            label=f"averaged model: -c/(alpha + c) x = {slope:.3f} x (paper IV-A)")
    ax.axhline(0, color="grey", lw=0.5)
    ax.axvspan(-1, 1, color="0.9", zorder=0, label="left out of the line fit")
    ax.set_xlabel("T_amb - averaged T_set (degC), feedback only, T_amb constant")
    ax.set_ylabel("g = mean T - T_amb (degC)")
    ax.set_title(f"lock: T = {lock:.4f} degC (gate crossing {gate:.4f}) for |x| <= 0.2",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "closed_loop_g.png", dpi=120)
    plt.close(fig)
    print(json.dumps({k: v for k, v in result.items() if k != "scan"}, indent=1, default=float))
    return result


if __name__ == "__main__":
    import sys
    from pathlib import Path

    main(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parent / "results")
