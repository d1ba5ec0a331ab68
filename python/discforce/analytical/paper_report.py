"""The analytical model at the paper's eight settings, beside what the paper states.

Settings: sweep 6, 26, 45, 90 deg x tilt 0, 20 deg at 67 mm and 2 km/h with Table 4's measured rpm
(Khosravani et al. 2023). The paper's measured forces are only plotted (Figures 10-11), so the model is
compared with the stated effects of section 3 (tilt reductions, trends over sweep) and, for the rotation,
with Table 4. These are the model's verdict, reported as they come out.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from discforce.analytical.inputs import Operation, Options
from discforce.analytical.model import predict
from discforce.analytical.presets import soil_preset
from discforce.data import paper_facts, table4_rpm

COMPONENTS = ("draught", "vertical", "side")
# A stated effect "agrees" when the model's reduction is within this many percentage points of the
# stated one: a reading aid for the table, not a test (the measured scatter is not given in the text).
AGREE_PP = 10.0
# Noise floor (choice): a force below which a ratio of two forces means nothing. The paper's load cells
# have a 5 kN capacity (section 2.1); 0.1 % of it, 5 N, is taken as what a measurement resolves. The
# model's own round-off (1e-13 N for a force that is zero by symmetry) lies far below it. A tilt effect
# is compared only where the force at both tilts is above the floor; otherwise its verdict is
# "not comparable", with the reason.
NOISE_FLOOR_N = 5.0


def paper_settings() -> list[tuple[float, float]]:
    f = paper_facts()["setup"]
    return [(s, t) for t in f["tilts_deg"] for s in f["sweeps_deg"]]


def run_settings(options: Options, soil_name: str = "sandy-loam-ttt") -> list[dict]:
    soil = soil_preset(soil_name)
    rows = []
    for sweep, tilt in paper_settings():
        p = predict(Operation(sweep=sweep, tilt=tilt), soil, None, options)
        free = predict(Operation(sweep=sweep, tilt=tilt, predict_rotation=True), soil, None, options)
        rows.append({
            "sweep_deg": sweep, "tilt_deg": tilt, "rpm": p.rpm, "rpm_source": p.rpm_source,
            "draught_N": p.draught_N, "vertical_N": p.vertical_N, "side_N": p.side_N,
            "resultant_N": p.resultant_N, "P_N": p.P_N, "chord_m": p.chord_m,
            "active_length_m": p.active_length_m, "b_z_m": p.b_z_m, "a_x_m": p.a_x_m,
            "delta_x_deg": p.delta_x_deg, "delta_z_deg": p.delta_z_deg, "predicted_rpm": free.rpm,
            "predicted_draught_N": free.draught_N, "predicted_vertical_N": free.vertical_N,
            "predicted_side_N": free.side_N,
        })
    return rows


def _value(rows, sweep, tilt, comp):
    for r in rows:
        if abs(r["sweep_deg"] - sweep) < 1e-9 and abs(r["tilt_deg"] - tilt) < 1e-9:
            return r[f"{comp}_N"]
    raise KeyError((sweep, tilt))


def stated_effects(rows: list[dict]) -> list[dict]:
    """Each stated effect of section 3 with the model's value beside it."""
    facts = paper_facts()
    out = []
    for e in facts["tilt_effect"]:
        x0 = _value(rows, e["sweep_deg"], 0.0, e["component"])
        x20 = _value(rows, e["sweep_deg"], 20.0, e["component"])
        below = [f"{x:.3g} N at tilt {t:g} deg" for x, t in ((x0, 0.0), (x20, 20.0)) if not abs(x) > NOISE_FLOOR_N]
        if below:
            model = math.nan
            verdict = "not comparable"
            reason = (f"the model's {e['component']} force is below the noise floor of {NOISE_FLOOR_N:g} N "
                      f"({', '.join(below)}), so its ratio is round-off")
        else:
            model = 100.0 * (x0 - x20) / x0
            verdict = "agrees" if abs(model - e["reduction_pct"]) <= AGREE_PP else "disagrees"
            reason = f"within {AGREE_PP:g} percentage points" if verdict == "agrees" else (
                f"{model - e['reduction_pct']:+.0f} percentage points from the stated value")
        out.append({
            "effect": f"tilt 0->20 deg lowers {e['component']} at sweep {e['sweep_deg']:g} deg",
            "stated": f"{e['reduction_pct']:.0f} %", "model": "-" if math.isnan(model) else f"{model:.0f} %",
            "stated_value": e["reduction_pct"], "model_value": model, "model_N": (x0, x20),
            "verdict": verdict, "reason": reason, "agrees": verdict == "agrees", "source": e["source"],
        })
    sweeps = facts["setup"]["sweeps_deg"]
    for tr in facts["trend"]:
        series = [_value(rows, s, 0.0, tr["component"]) for s in sweeps]
        pick = max if tr["kind"] == "max_at" else min
        at = sweeps[series.index(pick(series))]
        out.append({
            "effect": tr["text"] + " (tilt 0)", "stated": f"{tr['kind'].replace('_', ' ')} {tr['sweep_deg']:g} deg",
            "model": f"{tr['kind'].replace('_', ' ')} {at:g} deg", "stated_value": tr["sweep_deg"],
            "model_value": at, "verdict": "agrees" if at == tr["sweep_deg"] else "disagrees",
            "reason": "extreme among the paper's four sweeps at tilt 0", "agrees": bool(at == tr["sweep_deg"]),
            "source": tr["source"],
        })
    return out


def rpm_comparison(rows: list[dict]) -> list[dict]:
    out = []
    for r in rows:
        measured = table4_rpm(r["sweep_deg"], r["tilt_deg"])
        diff = None if not measured else 100.0 * (r["predicted_rpm"] - measured) / measured
        out.append({"sweep_deg": r["sweep_deg"], "tilt_deg": r["tilt_deg"], "table4_rpm": measured,
                    "predicted_rpm": r["predicted_rpm"], "difference_pct": diff})
    return out


def plot_forces(rows: list[dict], path: Path, extra: dict[str, list[dict]] | None = None) -> None:
    """Draught, vertical and side force against sweep for both tilts (the paper's Figures 10-11)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), sharex=True)
    series = {"analytical": rows} | (extra or {})
    styles = {0.0: "-", 20.0: "--"}
    for ax, comp in zip(axes, COMPONENTS):
        for name, rs in series.items():
            for tilt in (0.0, 20.0):
                pts = sorted((r["sweep_deg"], r[f"{comp}_N"]) for r in rs if abs(r["tilt_deg"] - tilt) < 1e-9)
                if pts:
                    ax.plot(*zip(*pts), styles[tilt], marker="o", label=f"{name}, tilt {tilt:g} deg")
        ax.set_title(f"{comp} force")
        ax.set_xlabel("sweep angle (deg)")
        ax.set_ylabel("force (N)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Forces on the disc against sweep (67 mm, 2 km/h, Table 4 rpm)")
    # fixed margins rather than tight_layout, which renders the figure once more (cold-start time)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.13, top=0.84, wspace=0.3)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(out: Path, options: Options, soil_name: str = "sandy-loam-ttt") -> dict:
    """Write analytical.csv, summary.json and forces_vs_sweep.png into ``out``; return the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = run_settings(options, soil_name)
    with open(out / "analytical.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    summary = {
        "source": paper_facts()["source"]["citation"],
        "options": options.model_dump(), "soil": soil_name, "rows": rows,
        "stated_effects": stated_effects(rows), "rpm_comparison": rpm_comparison(rows),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    plot_forces(rows, out / "forces_vs_sweep.png")
    return summary
