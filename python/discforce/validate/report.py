"""The validation report: figures, a self-contained report.html and metrics.json.

Figures (matplotlib, Agg backend, embedded in the HTML as base64 PNG and also written beside it):

* ``parity.png`` -- predicted against measured force, one panel per model, colour by component, with
  the 1:1 line (the style of Khosravani et al. 2023, Figure 12);
* ``sweep_tilt0.png``, ``sweep_tilt20.png`` -- draught, vertical and side force against sweep at
  tilt 0 and 20 deg, measured means with +/- 1 SD error bars, model predictions as open markers at the
  measured rows (with the rows' rpm where given) and, for the analytical model, a line over sweep with
  the rotation predicted by torque balance (no rpm is known between the measured sweeps), in the
  style of Figures 10-11, with the ASABE D497 range as a band on the draught panel.

metrics.json: ``{model: {component: {r2, r2_pearson, rmse_N, bias_N, n}, "pooled": {...}}}`` (and, for
``discforce paper``, ``by_source``: the forces at the paper's settings per model and soil with their
sources, :mod:`discforce.validate.sources`); r2 is
against the 1:1 line, r2_pearson the squared correlation (see :mod:`discforce.validate.metrics`);
NaN is written as null. The ASABE D497 baseline appears as model ``asabe_d497`` with draught only.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from discforce.validate.asabe import D497Estimate  # noqa: E402
from discforce.validate.facts import FactCheck  # noqa: E402
from discforce.validate.measured import COMPONENTS, Measured  # noqa: E402
from discforce.validate.metrics import Metrics, compare, metrics_json  # noqa: E402
from discforce.validate.predictions import ModelPredictions  # noqa: E402

COLOURS = {"draught": "tab:blue", "vertical": "tab:orange", "side": "tab:green"}
MODEL_STYLE = {"analytical": ("-", "s"), "dem": ("--", "^")}

NO_MEASUREMENTS = ("No measured forces were given. The measured forces of Khosravani et al. (2023) are only "
                   "plotted (Figures 10-11) and are not available as numbers, so this report shows the models' "
                   "predictions and the paper's stated facts only. Give a file with --measured (format: "
                   "discforce.validate.measured), or --synthetic for a demonstration with model-made data.")
SYNTHETIC_BANNER = ("SYNTHETIC DATA: the 'measured' forces below were made from a model with random noise. "
                    "They are not measurements; agreement with them says nothing about the model's accuracy.")


@dataclass
class ReportResult:
    """Paths written and the metrics computed."""

    html: Path
    metrics_json: Path
    figures: dict[str, Path]
    metrics: dict[str, dict[str, Metrics]] = field(default_factory=dict)
    by_source: list = field(default_factory=list)  # the SourceColumns of the by-source table


def compute_metrics(measured: Measured | None, predictions: list[ModelPredictions],
                    baseline: D497Estimate | None = None) -> dict[str, dict[str, Metrics]]:
    """Per model, per component and pooled (see :func:`discforce.validate.metrics.compare`)."""
    out: dict[str, dict[str, Metrics]] = {}
    empty = {c: np.zeros(0) for c in COMPONENTS}
    meas = measured.forces if measured is not None else empty
    for p in predictions:
        out[p.name] = compare(p.forces if measured is not None else empty, meas)
    if baseline is not None:
        n = 0 if measured is None else len(measured)
        out["asabe_d497"] = compare({"draught": np.full(n, baseline.D_N)}, {"draught": meas["draught"]},
                                    components=("draught",))
    return out


def _png(fig, tight: bool = True) -> bytes:
    """The figure as PNG bytes; ``tight=False`` for a figure laid out with fixed margins (a tight
    bounding box draws the figure once more to measure it: cold-start time of ``discforce paper``)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight" if tight else None,
                pil_kwargs={"compress_level": 1})  # as paper_report.plot_forces: quicker, about 7 % larger
    plt.close(fig)
    return buf.getvalue()


def parity_figure(measured: Measured, predictions: list[ModelPredictions],
                  met: dict[str, dict[str, Metrics]]) -> bytes | None:
    """Predicted vs measured with the 1:1 line, one panel per model (Figure 12 style)."""
    models = [p for p in predictions if any(np.isfinite(p.forces[c]).any() for c in COMPONENTS)]
    if not models or measured is None or not len(measured):
        return None
    fig, axes = plt.subplots(1, len(models), figsize=(4.6 * len(models), 4.4), squeeze=False)
    for ax, p in zip(axes[0], models):
        lo, hi = math.inf, -math.inf
        for c in COMPONENTS:
            x, y = measured.forces[c], p.forces[c]
            ok = np.isfinite(x) & np.isfinite(y)
            if not ok.any():
                continue
            xerr = measured.sd[c][ok]
            ax.errorbar(x[ok], y[ok], xerr=np.where(np.isfinite(xerr), xerr, 0.0), fmt="o", color=COLOURS[c],
                        ms=5, capsize=2, lw=0.8, label=c)
            lo, hi = min(lo, x[ok].min(), y[ok].min()), max(hi, x[ok].max(), y[ok].max())
        pad = 0.05 * (hi - lo if hi > lo else 1.0)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k-", lw=0.8, label="1:1")
        ax.set_xlim(lo - pad, hi + pad)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_aspect("equal")
        m = met[p.name]["pooled"]
        ax.set_title(p.label)
        ax.text(0.04, 0.96, f"R² (1:1) = {_f(m.r2, 3)}\nr² (Pearson) = {_f(m.r2_pearson, 3)}\n"
                f"RMSE = {_f(m.rmse_N, 1)} N, n = {m.n}", transform=ax.transAxes, va="top", fontsize=8)
        ax.set_xlabel("measured force (N)")
        ax.set_ylabel("predicted force (N)")
        ax.legend(loc="lower right", fontsize=8)
        ax.grid(alpha=0.3)
    return _png(fig)


def sweep_figure(tilt: float, measured: Measured | None, predictions: list[ModelPredictions],
                 baseline: D497Estimate | None) -> bytes | None:
    """Forces against sweep at one tilt: measured +/- 1 SD and the models (Figures 10-11 style)."""
    sel = np.isclose(measured.tilt_deg, tilt) if measured is not None and len(measured) else np.zeros(0, bool)
    has_model = any(tilt in p.curves or any(np.isclose(k[1], tilt) for k in p.paper) for p in predictions)
    if not sel.any() and not has_model:
        return None
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    if sel.any():
        from discforce.validate.predictions import _common_setting

        d, v = _common_setting(measured, sel)
        same = sel & np.isclose(measured.depth_m, d) & np.isclose(measured.speed_m_s, v)
        subtitle = f"depth {d * 1e3:g} mm, speed {v * 3.6:.3g} km/h"
        if (sel & ~same).any():
            subtitle += f" ({int((sel & ~same).sum())} rows at other depths/speeds not shown)"
    else:
        same = sel
        subtitle = "paper's setting: depth 67 mm, speed 2 km/h"
    for ax, c in zip(axes, COMPONENTS):
        if same.any():
            order = np.argsort(measured.sweep_deg[same])
            x = measured.sweep_deg[same][order]
            y = measured.forces[c][same][order]
            e = measured.sd[c][same][order]
            ok = np.isfinite(y)
            if ok.any():
                ax.errorbar(x[ok], y[ok], yerr=np.where(np.isfinite(e[ok]), e[ok], 0.0), fmt="ko", capsize=3,
                            ms=5, label="measured" if not (measured.synthetic) else "synthetic 'measured'")
        for p in predictions:
            ls, mk = MODEL_STYLE.get(p.name, ("-.", "d"))
            if tilt in p.curves:
                cv = p.curves[tilt]
                ax.plot(cv["sweep_deg"], cv[c], ls, color=COLOURS[c], label=f"{p.label}, rpm predicted")
                if same.any():
                    given = np.isfinite(measured.rpm[same]).any()
                    ax.plot(measured.sweep_deg[same], p.forces[c][same], mk, color=COLOURS[c], mfc="none", ms=6,
                            label=f"{p.label} at the rows{' (their rpm)' if given else ''}")
            elif same.any() and np.isfinite(p.forces[c][same]).any():
                order = np.argsort(measured.sweep_deg[same])
                ax.plot(measured.sweep_deg[same][order], p.forces[c][same][order], ls + mk, color=COLOURS[c],
                        mfc="none", label=p.label)
            else:
                pts = sorted((k[0], row.get(f"{c}_N", math.nan)) for k, row in p.paper.items()
                             if np.isclose(k[1], tilt) and isinstance(row, dict) and f"{c}_N" in row)
                if pts:
                    ax.plot([a for a, _ in pts], [b for _, b in pts], ls + mk, color=COLOURS[c], mfc="none",
                            label=p.label)
        if c == "draught" and baseline is not None:
            ax.axhspan(baseline.low_N, baseline.high_N, color="0.85", zorder=0,
                       label=f"ASABE D497 (recalled) ±{baseline.range_pct:g} %")
            ax.axhline(baseline.D_N, color="0.5", lw=0.8, zorder=0)
        ax.axhline(0.0, color="k", lw=0.4)
        ax.set_xlabel("sweep angle β (deg)")
        ax.set_ylabel(f"{c} force (N)")
        ax.set_title(c)
        ax.set_xlim(0, 92)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"tilt {tilt:g} deg; {subtitle}", fontsize=10)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.14, top=0.88, wspace=0.28)
    return _png(fig, tight=False)


def _f(x, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return html.escape(str(x))


def _metrics_table(met: dict[str, dict[str, Metrics]], labels: dict[str, str]) -> str:
    rows = ["<tr><th>model</th><th>component</th><th>R² (1:1 line)</th><th>r² (Pearson, fitted line)</th>"
            "<th>RMSE (N)</th><th>bias, pred − meas (N)</th><th>n</th></tr>"]
    for model, comps in met.items():
        for comp in (*COMPONENTS, "pooled"):
            if comp not in comps:
                continue
            m = comps[comp]
            cls = ' class="pooled"' if comp == "pooled" else ""
            rows.append(f"<tr{cls}><td>{html.escape(labels.get(model, model))}</td><td>{comp}</td><td>{_f(m.r2)}</td>"
                        f"<td>{_f(m.r2_pearson)}</td><td>{_f(m.rmse_N, 1)}</td><td>{_f(m.bias_N, 1)}</td>"
                        f"<td>{m.n}</td></tr>")
    return "<table>" + "".join(rows) + "</table>"


def _facts_table(facts: list[FactCheck], models: list[str]) -> str:
    head = "".join(f"<th>{html.escape(m)}: computed</th><th>{html.escape(m)}: vs stated</th>" for m in models)
    rows = [f"<tr><th>source</th><th>fact</th><th>stated</th>{head}<th>note</th></tr>"]
    for fc in facts:
        digits = 2 if fc.unit == "rpm" else (3 if fc.id.startswith("r2") else 1)
        stated = _f(fc.stated, digits) if isinstance(fc.stated, float) else _f(fc.stated)
        cells = ""
        for m in models:
            v = fc.computed.get(m)
            cells += f"<td>{_f(v, digits) if isinstance(v, float) else ('–' if v is None else _f(v))}</td>"
            cells += f"<td>{html.escape(fc.verdict.get(m, '–'))}</td>"
        rows.append(f"<tr><td>{html.escape(fc.source)}</td><td>{html.escape(fc.statement)}</td>"
                    f"<td>{stated} {html.escape(fc.unit)}</td>{cells}<td>{html.escape(fc.note)}</td></tr>")
    return "<table>" + "".join(rows) + "</table>"


def _baseline_table(b: D497Estimate, met: dict[str, dict[str, Metrics]]) -> str:
    m = met.get("asabe_d497", {}).get("draught")
    score = "" if m is None or m.n == 0 else f" Against the measured draught: RMSE {_f(m.rmse_N, 1)} N, bias " \
                                             f"{_f(m.bias_N, 1)} N, n = {m.n}."
    return (
        "<table><tr><th>implement class</th><th>texture</th><th>D = F (A + B S + C S²) W T</th><th>range</th>"
        "<th>source</th></tr>"
        f"<tr><td>{html.escape(b.implement)}</td><td>{b.texture} (F = {b.F:g})</td>"
        f"<td>{b.D_N:.0f} N (A = {b.A:g} N/{b.width_unit}, W = {b.width:g} {b.width_unit}, S = {b.speed_km_h:.3g} km/h, "
        f"T = {b.depth_factor:g})</td><td>±{b.range_pct:g} %: {b.low_N:.0f} to {b.high_N:.0f} N</td>"
        f"<td>{html.escape(b.source)}; {html.escape(b.status)}</td></tr></table>"
        f"<p>D497 has no class for a single flat disc opener: this is the nearest per-row class, a whole row unit, "
        f"independent of depth, sweep and tilt. It is an order-of-magnitude baseline, not a model.{score}</p>")


def _measured_table(measured: Measured, predictions: list[ModelPredictions]) -> str:
    head = "<tr><th>row</th><th>sweep (deg)</th><th>tilt (deg)</th><th>depth (mm)</th><th>speed (m/s)</th>" \
           "<th>rpm</th>" + "".join(f"<th>{c} (N)</th>" for c in COMPONENTS) + \
           "".join(f"<th>{html.escape(p.name)}: {c} (N)</th>" for p in predictions for c in COMPONENTS) + "</tr>"
    rows = [head]
    for i in range(len(measured)):
        cells = [str(int(measured.rows[i])), f"{measured.sweep_deg[i]:g}", f"{measured.tilt_deg[i]:g}",
                 f"{measured.depth_m[i] * 1e3:g}", f"{measured.speed_m_s[i]:.3g}", _f(float(measured.rpm[i]), 2)]
        for c in COMPONENTS:
            v, e = float(measured.forces[c][i]), float(measured.sd[c][i])
            cells.append(_f(v, 1) + ("" if not math.isfinite(e) else f" ± {e:.1f}"))
        for p in predictions:
            for c in COMPONENTS:
                cells.append(_f(float(p.forces[c][i]), 1))
        rows.append("<tr>" + "".join(f"<td>{x}</td>" for x in cells) + "</tr>")
    return "<table>" + "".join(rows) + "</table>"


_CSS = """
body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.8em 0;font-size:0.85em}
td,th{border:1px solid #bbb;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#eee} tr.pooled td{font-weight:bold}
.banner{background:#fde2e1;border:2px solid #c33;padding:0.7em;font-weight:bold}
.note{background:#eef4fb;border-left:4px solid #58a;padding:0.5em 0.8em}
img{max-width:100%}
"""


def write_report(out_dir: str | Path, measured: Measured | None, predictions: list[ModelPredictions],
                 facts: list[FactCheck] | None = None, baseline: D497Estimate | None = None,
                 notes: list[str] | None = None, title: str = "discforce validation",
                 by_source: list | None = None) -> ReportResult:
    """Write report.html, metrics.json and the figure PNGs into ``out_dir`` (created).

    ``by_source``: :class:`~discforce.validate.sources.SourceColumn` s, the paper's settings with one
    column per model and soil, each headed by its source; in report.html as a table and in metrics.json
    under ``by_source`` (:func:`~discforce.validate.sources.columns_json`)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    met = compute_metrics(measured, predictions, baseline)
    labels = {p.name: p.label for p in predictions}
    labels["asabe_d497"] = "ASABE D497 baseline"

    figures: dict[str, bytes] = {}
    if measured is not None and len(measured):
        png = parity_figure(measured, predictions, met)
        if png:
            figures["parity.png"] = png
    for tilt in (0.0, 20.0):
        png = sweep_figure(tilt, measured, predictions, baseline)
        if png:
            figures[f"sweep_tilt{tilt:g}.png"] = png
    fig_paths = {}
    for name, data in figures.items():
        (out / name).write_bytes(data)
        fig_paths[name] = out / name

    metrics_path = out / "metrics.json"
    doc = metrics_json(met)
    if by_source:
        from discforce.validate.sources import columns_json

        doc["by_source"] = columns_json(by_source)
    metrics_path.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")

    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
             f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>"]
    if measured is None or not len(measured):
        parts.append(f"<p class='note'>{html.escape(NO_MEASUREMENTS)}</p>")
    else:
        if measured.synthetic:
            parts.append(f"<p class='banner'>{html.escape(SYNTHETIC_BANNER)}</p>")
        parts.append(f"<p>Measurements: <code>{html.escape(measured.source)}</code>, {len(measured)} rows, "
                     f"{measured.n_values} force values.</p>")
        if measured.comments:
            parts.append("<p>File comments:<br>" + "<br>".join(html.escape(c) for c in measured.comments) + "</p>")
    for n in notes or []:
        parts.append(f"<p class='note'>{html.escape(n)}</p>")
    for p in predictions:
        for n in p.notes:
            parts.append(f"<p class='note'>{html.escape(p.label)}: {html.escape(n)}</p>")

    if by_source:
        from discforce.validate.sources import columns_html

        parts.append("<h2>The paper's settings by source</h2>")
        parts.append("<p>Forces at the paper's eight settings (depth 67 mm, 2 km/h; Table 4 rpm for the "
                     "analytical model), one column per model and soil; under the table, where each column's "
                     "numbers came from: the soil preset or file with its c, phi, c_a, delta and bulk density, "
                     "or the DEM run folders with their bed's Y, xi and mu_r.</p>")
        parts.append(columns_html(by_source))
    if measured is not None and len(measured):
        parts.append("<h2>Agreement with the measurements</h2>")
        parts.append("<p>R² (1:1 line) = 1 − SS<sub>res</sub>/SS<sub>tot</sub> with the residuals of the "
                     "predictions themselves, so bias and wrong slope count against it (it can be negative). "
                     "r² (Pearson) is the squared correlation, equal to the R² of a line fitted through the points: "
                     "a model off by a constant factor still scores 1. Khosravani et al. (2023, Figure 12) quote "
                     "R² = 0.95 (analytical) and 0.85 (DEM) over 24 pooled points without saying which; "
                     "'pooled' rows here pool the components the same way.</p>")
        parts.append(_metrics_table(met, labels))
    for name, data in figures.items():
        caption = {"parity.png": "Predicted against measured force (style of the paper's Figure 12).",
                   "sweep_tilt0.png": "Forces against sweep at 0 deg tilt (style of the paper's Figure 10).",
                   "sweep_tilt20.png": "Forces against sweep at 20 deg tilt (style of the paper's Figure 11)."}.get(name, "")
        parts.append(f"<figure><img alt='{name}' src='data:image/png;base64,{base64.b64encode(data).decode()}'>"
                     f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    if baseline is not None:
        parts.append("<h2>ASABE D497 baseline</h2>")
        parts.append(_baseline_table(baseline, met))
    if facts:
        models = [p.name for p in predictions]
        parts.append("<h2>The paper's stated facts</h2>")
        parts.append("<p>Facts stated in Khosravani et al. (2023), Agriculture 13, 202, beside each model's value at "
                     "the paper's settings (depth 67 mm, 2 km/h). 'pp' are percentage points.</p>")
        parts.append(_facts_table(facts, models))
    if measured is not None and len(measured):
        parts.append("<h2>Data and predictions</h2>")
        parts.append(_measured_table(measured, predictions))
    parts.append("</body></html>")
    html_path = out / "report.html"
    html_path.write_text("\n".join(parts))
    return ReportResult(html=html_path, metrics_json=metrics_path, figures=fig_paths, metrics=met,
                        by_source=list(by_source or []))
