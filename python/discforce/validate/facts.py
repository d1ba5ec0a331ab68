"""The facts stated in Khosravani et al. (2023) as checks a model can pass or fail.

Source of the facts: :func:`discforce.data.paper_facts` (``data/khosravani2023.toml``, which names the
table or section of each). What is checked, for each model that has predictions at the paper's eight
settings (sweep beta in {6, 26, 45, 90} deg x tilt alpha_t in {0, 20} deg, depth d = 67 mm,
V = 2 km/h):

* **Tilt effects** (section 3): the reduction of each force from alpha_t = 0 to 20 deg,
  100 (F_0 - F_20) / F_0, computed beside the stated percentage; the difference is in percentage
  points. The paper's percentages are of the *measured* forces; a model matches them only as far as
  it reproduces the measurements. Where the force at either tilt is below the noise floor
  (``config.constants.FORCE_NOISE_FLOOR_N``) the ratio is round-off: no number, "not comparable".
* **Trends** (section 3): side force highest at 26 deg sweep, vertical force lowest at 26 deg, on the
  0-deg tilt series; computed as the sweep of the extreme among the four sweeps.
* **Table 4** rotation: the measured rpm beside the model's predicted rpm (torque balance, ``rpm =
  predict``), where the model predicts one.
* **R^2** (section 3, Figure 12): the stated values beside those computed against the measurements
  given to the validation, both the 1:1-line R^2 and the squared Pearson correlation (see
  :mod:`discforce.validate.metrics`), when measurements are given.
* **Table 1** (analytical minus measured force, %, by sweep at rake 70 and 90 deg): listed as stated
  only. It cannot be recomputed: the measured forces are only plotted (Figures 10-11, not in the text),
  and the paper does not say which force (draught, resultant, ...) the percentage is of.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from discforce.config.constants import FORCE_NOISE_FLOOR_N
from discforce.data import paper_facts

# A model's predictions at some settings: {(sweep_deg, tilt_deg): {"draught_N": .., "vertical_N": ..,
# "side_N": .., "rpm": ..}}; a missing key or NaN is "not predicted".
ModelTable = dict[tuple[float, float], dict[str, float]]


def paper_settings() -> list[tuple[float, float]]:
    """The paper's eight (sweep_deg, tilt_deg) settings (section 2.1)."""
    s = paper_facts()["setup"]
    return [(float(b), float(t)) for t in s["tilts_deg"] for b in s["sweeps_deg"]]


def paper_operation_kwargs() -> dict[str, float]:
    """Depth (m) and speed (m/s) of the paper's tests (section 2.1)."""
    s = paper_facts()["setup"]
    return {"depth": float(s["depth_m"]), "speed": float(s["speed_km_h"]) / 3.6}


def _get(table: ModelTable | None, sweep: float, tilt: float, key: str) -> float:
    if not table:
        return math.nan
    for (b, t), row in table.items():
        if abs(b - sweep) < 1e-6 and abs(t - tilt) < 1e-6:
            v = row.get(key)
            return math.nan if v is None else float(v)
    return math.nan


def _get_error(table: ModelTable | None, sweep: float, tilt: float) -> str:
    for (b, t), row in (table or {}).items():
        if abs(b - sweep) < 1e-6 and abs(t - tilt) < 1e-6:
            return str(row.get("error", ""))
    return ""


@dataclass
class FactCheck:
    """One stated fact beside each model's computed value.

    ``stated``: the paper's value (or text); ``computed[model]``: the model's value, NaN/None when the
    model has no prediction for it; ``verdict[model]``: a short comparison ("+3.1 pp", "holds", ...).
    """

    id: str
    source: str
    statement: str
    stated: Any
    unit: str = ""
    computed: dict[str, Any] = field(default_factory=dict)
    verdict: dict[str, str] = field(default_factory=dict)
    note: str = ""

    def to_dict(self) -> dict:
        def clean(v):
            if isinstance(v, float) and not math.isfinite(v):
                return None
            return v

        return {"id": self.id, "source": self.source, "statement": self.statement, "stated": clean(self.stated),
                "unit": self.unit, "computed": {k: clean(v) for k, v in self.computed.items()},
                "verdict": dict(self.verdict), "note": self.note}


def check_facts(tables: dict[str, ModelTable], rpm_tables: dict[str, ModelTable] | None = None,
                r2_computed: dict[str, dict[str, float]] | None = None) -> list[FactCheck]:
    """Check every stated fact against each model's predictions at the paper's settings.

    tables: {model name: predictions at the paper's settings} (forces; rpm as used).
    rpm_tables: {model name: predictions whose "rpm" is the model's own prediction of the rotation}.
    r2_computed: {model name: {"r2": .., "r2_pearson": ..}} pooled against the given measurements.
    """
    facts = paper_facts()
    out: list[FactCheck] = []
    models = list(tables)

    for te in facts["tilt_effect"]:
        comp, sweep, stated = te["component"], float(te["sweep_deg"]), float(te["reduction_pct"])
        fc = FactCheck(id=f"tilt-{comp}-{sweep:g}", source=te["source"],
                       statement=f"tilting 0 -> 20 deg lowers the {comp} force at {sweep:g} deg sweep by",
                       stated=stated, unit="%")
        for m in models:
            f0 = _get(tables[m], sweep, 0.0, f"{comp}_N")
            f20 = _get(tables[m], sweep, 20.0, f"{comp}_N")
            below = [f"{x:.2g} N at tilt {t:g} deg" for x, t in ((f0, 0.0), (f20, 20.0))
                     if math.isfinite(x) and not abs(x) > FORCE_NOISE_FLOOR_N]
            if math.isfinite(f0) and math.isfinite(f20) and below:
                # a ratio of round-off (a force zero by symmetry) is no number to print
                fc.computed[m] = math.nan
                fc.verdict[m] = (f"not comparable: the {comp} force is below the noise floor of "
                                 f"{FORCE_NOISE_FLOOR_N:g} N ({', '.join(below)})")
            elif math.isfinite(f0) and math.isfinite(f20):
                red = 100.0 * (f0 - f20) / f0
                fc.computed[m] = red
                fc.verdict[m] = f"{red - stated:+.1f} pp"
            else:
                fc.computed[m] = math.nan
                fc.verdict[m] = "no prediction at both tilts"
        fc.note = "percent of the 0-deg force; the paper's values are of the measured forces"
        out.append(fc)

    sweeps = [float(b) for b in facts["setup"]["sweeps_deg"]]
    for tr in facts["trend"]:
        comp, kind, stated = tr["component"], tr["kind"], float(tr["sweep_deg"])
        fc = FactCheck(id=f"trend-{comp}-{kind}", source=tr["source"], statement=tr["text"], stated=stated,
                       unit="deg sweep", note="extreme among the sweeps 6, 26, 45, 90 deg at 0 deg tilt")
        for m in models:
            vals = [_get(tables[m], b, 0.0, f"{comp}_N") for b in sweeps]
            if all(math.isfinite(v) for v in vals):
                pick = max if kind == "max_at" else min
                at = sweeps[vals.index(pick(vals))]
                fc.computed[m] = at
                fc.verdict[m] = "holds" if abs(at - stated) < 1e-6 else "does not hold"
            else:
                fc.computed[m] = math.nan
                fc.verdict[m] = "no prediction at all four sweeps"
        out.append(fc)

    t4 = facts["table4"]
    for tilt, key in ((0.0, "rpm_tilt0"), (20.0, "rpm_tilt20")):
        for b, rpm in zip(t4["sweep_deg"], t4[key]):
            b, rpm = float(b), float(rpm)
            fc = FactCheck(id=f"rpm-{b:g}-{tilt:g}", source=t4["source"],
                           statement=f"measured rotation at {b:g} deg sweep, {tilt:g} deg tilt", stated=rpm,
                           unit="rpm", note="predicted by the model's torque balance")
            for m in (rpm_tables or {}):
                pred = _get(rpm_tables[m], b, tilt, "rpm")
                fc.computed[m] = pred
                why = _get_error(rpm_tables[m], b, tilt)
                fc.verdict[m] = f"{pred - rpm:+.2f} rpm" if math.isfinite(pred) else (
                    f"not predicted: {why}" if why else "not predicted")
            out.append(fc)

    r2 = facts["r2"]
    for m in ("analytical", "dem"):
        stated = float(r2[m])
        fc = FactCheck(id=f"r2-{m}", source=r2["source"],
                       statement=f"coefficient of determination of the {m} model over the 24 pooled points",
                       stated=stated, note=r2.get("note", "") + "; computed values are against the measurements "
                       "given here (1:1 line R^2 / squared Pearson r)")
        got = (r2_computed or {}).get(m)
        if got is not None:
            fc.computed[m] = got.get("r2", math.nan)
            fc.verdict[m] = f"1:1 {got.get('r2', math.nan):.3f}, Pearson {got.get('r2_pearson', math.nan):.3f}"
        out.append(fc)

    t1 = facts["table1"]
    for rake, key in ((70, "difference_pct_rake70"), (90, "difference_pct_rake90")):
        for b, d in zip(t1["sweep_deg"], t1[key]):
            out.append(FactCheck(
                id=f"table1-{b:g}-rake{rake}", source=t1["source"],
                statement=f"analytical minus measured force at {b:g} deg sweep, rake {rake} deg", stated=float(d),
                unit="%", note="stated only: needs the measured forces, which are only plotted (Figures 10-11), "
                "and the paper does not say which force the percentage is of"))
    return out


def model_table(model: Callable, settings: list[tuple[float, float]] | None = None, soil=None, disc=None,
                options=None, predict_rotation: bool = False, **operation_kwargs) -> ModelTable:
    """Run ``model(operation, soil, disc, options)`` at the paper's settings (or ``settings``).

    The operation's depth and speed are the paper's unless given in ``operation_kwargs``. With
    ``predict_rotation`` the model predicts the rpm instead of taking Table 4's. A setting where the
    model raises a DiscforceError (or NotImplementedError) is left out, its reason under "error".
    """
    from discforce.analytical.inputs import Operation
    from discforce.errors import DiscforceError

    kw = {**paper_operation_kwargs(), **operation_kwargs}
    out: ModelTable = {}
    for b, t in settings or paper_settings():
        op = Operation(sweep=b, tilt=t, predict_rotation=predict_rotation, **kw)
        try:
            pr = model(op, soil, disc, options)
        except (DiscforceError, NotImplementedError, ValueError) as exc:
            out[(b, t)] = {"error": str(exc)}  # type: ignore[dict-item]
            continue
        out[(b, t)] = prediction_row(pr)
    return out


def prediction_row(pr: Any) -> dict[str, float]:
    """draught_N, vertical_N, side_N, rpm of a Prediction (attributes or mapping)."""
    get = pr.get if isinstance(pr, dict) else (lambda k, d=math.nan: getattr(pr, k, d))
    return {k: float(get(k, math.nan)) for k in ("draught_N", "vertical_N", "side_N", "rpm")}
