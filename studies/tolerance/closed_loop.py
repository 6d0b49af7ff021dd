"""The closed loop's set point, measured as the same quantity as the averaged model's T_set.

The averaged model's T_set is the zero of the straight line through u~(T), the regulator's
mean output at constant core temperature, over the 7 levels within 3 degC of the crossing
(src/averaged.rs, t_set). Its closed-loop counterpart is the zero of the loop's equilibrium
line: with the ambient held at T_amb and feedback only (K = 0), the loop's mean core
temperature T settles at T_set + alpha/(alpha + c) (T_amb - T_set) (paper section IV-A), so

    g(T_amb) = T - T_amb = -c/(alpha + c) (T_amb - T_set),

a line of slope -0.14 through zero at T_set. This module fits that line to closed-loop runs
(sensitivity.closed_loop_t: the FMUs through the master) at T_amb = T_set + x for the offsets
in sensitivity.OFFSETS, and reads T_set off its zero
(sensitivity.equilibrium_line, line_differences).

Why not a root search on g, as root_search below (the study's first method) does: within 0.2..0.3 degC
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

import thermoreg
from thermoreg.studies import averaged_parameters
from thermoreg.studies.sensitivity import (STEP, averaged_t_set, closed_loop_t,
                                            line_differences)

def root_search(values: dict, t_start: float, tolerance: float = 1e-3,
                          evaluations: int = 8, **kwargs) -> dict:
    """The search this study once used, kept to show why it fails (main's "root_search"):
    the set point of one part combination as the closed loop shows it, the ambient
    temperature at which the loop holds the core at the ambient itself. There the plant
    needs no heating or cooling (alpha (T_amb - T) = A(V_out) = 0 on average), so the
    regulator's mean output is zero: the zero of u~ that the averaged model calls T_set, found
    here without the averaged model. It is the root of g(T_amb) = T(T_amb) - T_amb, with
    T(T_amb) the loop's mean core temperature (closed_loop_t); at equilibrium
    T = T_set' + alpha/(alpha + c)(T_amb - T_set'), so g is close to linear with slope
    -c/(alpha + c). The first step is a fixed-point step (T_amb <- T), then secant steps, until
    a step is below `tolerance` degC. Returns the root and the last step."""
    x0, g0 = t_start, closed_loop_t(values, t_start, **kwargs) - t_start
    x1 = x0 + g0
    step = g0
    for _ in range(evaluations - 1):
        if abs(step) < tolerance:
            break
        g1 = closed_loop_t(values, x1, **kwargs) - x1
        if g1 == g0:
            break
        step = -g1 * (x1 - x0) / (g1 - g0)
        x0, g0, x1 = x1, g1, x1 + step
    return {"t_set": x1, "last_step": step}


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
            found = root_search(values, t_set)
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
