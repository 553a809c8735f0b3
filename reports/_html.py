"""The report of a model ranking: one self-contained HTML file, and its tables and figures.

``report.html`` needs nothing but itself: figures are PNG data URIs, the style sheet
is inline, and there are no scripts, fonts or links to fetch. Sections: the dataset
and its provenance; the ranking table; the stacked comparison figure; per model its
topology, segment transmissibilities, parameters with 95 % intervals and
identifiability flags (and what the data cannot determine, in words), fit and
residuals, correlation heat map and multistart summary; finally software versions,
seeds and the data hash. Everything is drawn from the saved results, so
:func:`write_report` regenerates the same files (byte for byte) without refitting.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import matplotlib as mpl

from seatfit._errors import FitError
from seatfit._io import write_bytes, write_text
from seatfit.reports._fit_report import PARAMETER_COLUMNS, parameter_rows
from seatfit.reports._palette import model_color
from seatfit.reports._report_figures import MODEL_FIGURES, report_figures, result_model
from seatfit.reports._tables import (
    criterion_label,
    html_table,
    ranking_caption,
    ranking_csv,
    ranking_latex,
    ranking_markdown,
    ranking_table,
    to_html,
)
from seatfit.results import SPAN_FACTOR, Ranking

#: Resolution of the PNG figures, saved and embedded, in dots per inch.
DPI = 110
#: ``id`` of the ranking table in report.html.
RANKING_TABLE_ID = "ranking-table"

STYLE = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; color: #222;
       max-width: 1180px; margin: 2em auto; padding: 0 1em; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc;
     padding-bottom: 0.2em; margin-top: 2em; } h3 { margin-top: 1.4em; }
table.data, table.facts { border-collapse: collapse; font-size: 0.85em; margin: 0.8em 0; }
table.data th, table.data td, table.facts th, table.facts td {
  border: 1px solid #ddd; padding: 0.25em 0.5em; }
table.data th { background: #f2f2f2; } table.facts th { text-align: left; background: #f7f7f7; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.text { white-space: nowrap; }
.scroll { overflow-x: auto; }
.swatch { display: inline-block; width: 0.8em; height: 0.8em; margin-right: 0.35em;
          border-radius: 2px; vertical-align: -0.05em; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; }
figcaption { font-size: 0.85em; color: #555; }
.model { border-left: 6px solid #999; padding-left: 1em; margin-top: 2.5em; }
.warn { color: #a40000; } code { font-size: 0.9em; }
"""


def figure_bytes(figure, fmt: str) -> bytes:
    """``figure`` rendered as ``png`` or ``svg`` bytes, the same bytes on every run.

    PNG at :data:`DPI`; the SVG without a date and with fixed element ids.
    """
    buffer = io.BytesIO()
    with mpl.rc_context({"svg.hashsalt": "seatfit"}):
        figure.savefig(
            buffer, format=fmt, dpi=DPI, metadata={"Date": None} if fmt == "svg" else None
        )
    return buffer.getvalue()


def figure_files(figure, formats=("png", "svg")) -> dict[str, bytes]:
    """``figure`` rendered by :func:`figure_bytes` in each of ``formats``, laid out once.

    Saving a figure that has a layout engine runs the layout in a dry draw of every
    artist before the real one, for each format: most of the cost of a save. Here the
    layout runs once, as the PNG renderer (at :data:`DPI`) would run it; the positions
    are in figure-relative coordinates, so they hold for every format, which is then
    drawn once with the engine detached. The engine is put back afterwards, so the
    figure behaves as before for anyone who draws it again.
    """
    engine = figure.get_layout_engine()
    if engine is not None:
        dpi = figure.dpi
        figure.dpi = DPI
        try:
            engine.execute(figure)
        finally:
            figure.dpi = dpi
        # None (not "none", which keeps a placeholder engine that still triggers the
        # dry draw); the rc settings make None mean "no engine" whatever the user's rc.
        with mpl.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
            figure.set_layout_engine(None)
    try:
        return {fmt: figure_bytes(figure, fmt) for fmt in formats}
    finally:
        if engine is not None:
            figure.set_layout_engine(engine)


def write_report(folder, out=None) -> Path:
    """Write the report of the saved ranking in ``folder`` (no refitting).

    Reads ``folder/ranking.json`` and ``folder/<model>/fit.json``
    (:meth:`~seatfit.results.Ranking.load`) and writes, next to the report
    (``out``, default ``folder/report.html``): ``ranking.md``, ``ranking.tex``,
    ``ranking.csv`` and ``figures/<name>.png`` / ``.svg``. Returns the report's path.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FitError(
            "no such result folder",
            where=str(folder),
            fix="give a folder that `seatfit rank` or reports.write_ranking wrote",
        )
    ranking = Ranking.load(folder)
    out = Path(out) if out is not None else folder / "report.html"
    if out.suffix.lower() not in (".html", ".htm"):
        raise FitError(f"the report is HTML, got '{out.name}'", fix="end the name with .html")
    base = out.parent
    write_text(base / "ranking.md", ranking_markdown(ranking))
    write_text(base / "ranking.tex", ranking_latex(ranking))
    write_text(base / "ranking.csv", ranking_csv(ranking))
    images = {}
    for name, figure in report_figures(ranking).items():
        files = figure_files(figure)
        images[name] = files["png"]
        for fmt, data in files.items():
            write_bytes(base / "figures" / f"{name}.{fmt}", data)
    return write_text(out, report_html(ranking, images))


def report_html(ranking, images: dict[str, bytes]) -> str:
    """The report as one HTML document; ``images`` maps figure names (as
    :func:`~seatfit.reports.report_figures` names them) to PNG bytes."""
    name = ranking.dataset.get("name", "")
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>seatfit report: {_e(name)}</title>",
        f"<style>{STYLE}</style></head><body>",
        f"<h1>Which model describes '{_e(name)}'?</h1>",
        f"<p>seatfit ranked {len(ranking.rows)} lumped-parameter models of the seated human "
        f"by {_e(criterion_label(ranking.criterion))}; the best is "
        f"<strong>{_e(ranking.best)}</strong>.</p>",
        _dataset_section(ranking),
        _ranking_section(ranking),
        '<section id="comparison"><h2>Fitted models over the data</h2>',
        figure_html(
            images["comparison"], "Each model's fitted curve over the data, one panel each"
        ),
        "</section>",
    ]
    for row in sorted(ranking.rows, key=lambda r: r["rank"]):
        parts.append(_model_section(ranking, row["model"], ranking.results[row["model"]], images))
    parts += [_provenance_section(ranking), "</body></html>", ""]
    return "\n".join(parts)


def _e(value) -> str:
    """``value`` as HTML text."""
    return html.escape(str(value))


def facts_table(pairs) -> str:
    """A table of facts: per ``(heading, cell)`` pair a row; ``cell`` is HTML."""
    rows = "".join(f"<tr><th>{_e(k)}</th><td>{v}</td></tr>" for k, v in pairs)
    return f'<table class="facts">{rows}</table>'


def figure_html(png: bytes, caption: str) -> str:
    """A ``<figure>`` of the PNG bytes ``png`` (a data URI) with its caption."""
    data = base64.b64encode(png).decode("ascii")
    return (
        f'<figure><img src="data:image/png;base64,{data}" alt="{_e(caption)}">'
        f"<figcaption>{_e(caption)}</figcaption></figure>"
    )


def _dataset_section(ranking) -> str:
    ds = ranking.dataset
    first = next(iter(ranking.results.values()), None)
    pairs = [
        ("name", _e(ds.get("name", ""))),
        ("sha256", f"<code>{_e(ds.get('sha256', ''))}</code>"),
        ("synthetic", "yes" if ds.get("synthetic") else "no"),
        ("source", _e(ds.get("source") or "(not given)")),
    ]
    if ds.get("path"):
        pairs.append(("file", f"<code>{_e(ds['path'])}</code>"))
    truth = ds.get("truth")
    if ds.get("synthetic"):
        if truth:
            told = ", ".join(
                f"{key} {_e(truth[key])}" for key in ("model", "noise", "seed") if key in truth
            )
            pairs.append(("how generated", f"{told}; {_e(truth.get('generator', ''))}"))
        else:
            pairs.append(("how generated", "not recorded in the data file"))
    for i, note in enumerate(ds.get("history") or []):
        pairs.append(("history" if i == 0 else "", _e(note)))
    if first is not None:
        f = first.frequency_hz
        pairs += [
            ("responses fitted", _e(", ".join(ranking.responses))),
            ("frequencies", f"{f.size}, {f.min():g}-{f.max():g} Hz"),
            ("points per fit", str(first.criteria.points)),
        ]
    return f'<section id="dataset"><h2>Dataset</h2>{facts_table(pairs)}</section>'


def _ranking_section(ranking) -> str:
    return (
        '<section id="ranking"><h2>Ranking</h2>'
        f"<p>{_e(ranking_caption(ranking))} Lower AIC, AICc, BIC and hold-out error are "
        "better; the Akaike weights use AICc. Hold-out error: each of the bands is left out "
        "in turn, the model refitted on the rest predicts it; the RMS of the weighted "
        "prediction errors. <em>identified</em>: directions the data determine / free "
        "parameters. <em>optimum confirmed</em>: independent paths of the search (a start "
        "and the hops from its end points, or an epoch's crossovers and extra starts where "
        "none did) that reach the model's best cost.</p>"
        + "".join(f'<p class="warn">{_e(line)}</p>' for line in ranking.verdict)
        + f'<div class="scroll">{to_html(ranking_table(ranking), RANKING_TABLE_ID)}</div>'
        "</section>"
    )


def _model_section(ranking, name: str, result, images: dict[str, bytes]) -> str:
    row = next(r for r in ranking.rows if r["model"] == name)
    ident = result.identifiability
    title = result_model(result).title
    status = (
        f"converged ({_e(result.message)})"
        if result.success
        else f'<span class="warn">NOT CONVERGED: {_e(result.message)}</span>'
    )
    heads = dict(MODEL_FIGURES)
    parts = [
        f'<section class="model" id="model-{_e(name)}" '
        f'style="border-left-color:{model_color(name)}">',
        f'<h2><span class="swatch" style="background:{model_color(name)}"></span>'
        f"{_e(name)}: {_e(title)}</h2>",
        f"<p>Rank {row['rank']} of {len(ranking.rows)}; {status}; "
        f"identifiability {_e(ident.summary)}.</p>",
        f"<h3>{heads['schematic']}</h3>",
        figure_html(images[f"{name}_schematic"], f"{name}: masses, springs and dampers"),
        f"<h3>{heads['segments']}</h3>",
        figure_html(
            images[f"{name}_segments"], f"{name}: modulus of every segment's transmissibility"
        ),
        "<h3>Parameters</h3>",
        _parameter_table(result),
        _undetermined(result),
        f"<h3>{heads['residuals']}</h3>",
        figure_html(images[f"{name}_residuals"], f"{name}: data, fit and weighted residuals"),
        f"<h3>{heads['correlation']}</h3>",
        figure_html(images[f"{name}_correlation"], f"{name}: correlations of the free parameters"),
        f"<h3>{heads['multistart']}</h3>",
        _multistart_text(result),
        figure_html(images[f"{name}_multistart"], f"{name}: final cost of every start"),
        "</section>",
    ]
    return "\n".join(parts)


def _parameter_table(result) -> str:
    numeric = [c not in ("name", "unit", "flags") for c in PARAMETER_COLUMNS]
    table = html_table(
        PARAMETER_COLUMNS, parameter_rows(result), numeric, attributes=' class="data parameters"'
    )
    return (
        f"<p>Values in SI units; 95 % intervals from the linearisation at the optimum "
        f"(log space for positive parameters); <em>undetermined</em>: the interval spans more "
        f"than a factor {SPAN_FACTOR:g}; <em>at bound</em>: the optimum is on the search "
        "box.</p>"
        f'<div class="scroll">{table}</div>'
    )


def _undetermined(result) -> str:
    ident = result.identifiability
    if not ident.undetermined:
        return (
            f"<p>The data determine every one of the {ident.free_parameters} free parameters.</p>"
        )
    items = []
    for d in ident.undetermined:
        log_span = 2 * 1.96 * d.log_stderr
        if log_span < math.log(1e6):
            extent = f"95 % interval spans a factor {math.exp(log_span):.3g}"
        elif math.isfinite(log_span):
            extent = "95 % interval spans more than a factor 1e6"
        else:
            extent = "not seen by the data at all"
        items.append(f"<li>{_e(d.description)} ({extent})</li>")
    return (
        f"<p>The data determine {ident.rank} of {ident.free_parameters} directions in "
        "parameter space; they cannot tell apart:</p>"
        f"<ul>{''.join(items)}</ul>"
    )


def _multistart_text(result) -> str:
    m = result.multistart
    counts: dict[str, int] = {}
    for s in m.status:
        message = m.messages.get(int(s), str(s))
        counts[message] = counts.get(message, 0) + 1
    outcomes = "; ".join(f"{n} {_e(msg)}" for msg, n in counts.items())
    sentences = m.summary(result.seed)
    evidence = " ".join(
        f'<span class="warn">{_e(t)}</span>' if t.startswith("NOT CONFIRMED") else _e(t)
        for t in sentences
    )
    return (
        f"<p>{evidence}</p><p>{m.cost.size} runs; the best cost "
        f"{float(m.cost[m.best_index]):.6g} (start {m.best_index}) is reached, within a "
        f"relative {m.rtol:g}, by {m.fraction_at_best:.0%} of them. Outcomes: {outcomes}.</p>"
    )


def _provenance_section(ranking) -> str:
    ds = ranking.dataset
    pairs = [
        ("data sha256", f"<code>{_e(ds.get('sha256', ''))}</code>"),
        ("seed", str(ranking.seed)),
        ("starts per fit", str(ranking.starts)),
        ("hold-out bands", str(ranking.holdout_bands)),
        ("criterion", _e(criterion_label(ranking.criterion))),
    ]
    methods = sorted({r.method for r in ranking.results.values()})
    pairs.append(("method", _e(", ".join(methods))))
    pairs += [(package, _e(version)) for package, version in ranking.versions.items()]
    return (
        '<section id="provenance"><h2>Software, seeds and data hash</h2>'
        f"{facts_table(pairs)}<p>Regenerate this report from the saved results with "
        "<code>seatfit report DIR</code>.</p></section>"
    )
