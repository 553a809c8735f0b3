"""Readable renderings of a FitResult: a text report and an HTML one for notebooks.

Numbers are rounded by :func:`~seatfit.reports.format_number` (5 significant digits
unless a column says otherwise); the parameter table, :func:`parameter_rows`, is the
one the report (``_html.py``) shows too.
"""

from __future__ import annotations

import html
import math

from seatfit.reports._tables import format_number, html_table


def _num(x: float, digits: int = 5) -> str:
    return format_number(x, "significant", digits)


def _header_lines(r) -> list[str]:
    ds = r.dataset
    f = r.frequency_hz
    m = r.multistart
    lines = [
        f"model {r.model} ({r.dof} DOF) on dataset '{ds['name']}' "
        f"(sha256 {ds['sha256'][:12]}{', synthetic' if ds.get('synthetic') else ''})",
        f"responses {', '.join(r.responses)}; {f.min():g}-{f.max():g} Hz, {f.size} frequencies",
        f"method {r.method}, {r.starts} starts per round (seed {r.seed}); best reached by "
        f"{m.fraction_at_best:.0%} of starts",
        *m.summary(),
        r.message if r.success else f"NOT CONVERGED: {r.message}",
    ]
    if r.refine is not None:
        lines.append(
            f"refinement: Gaussian prior on log-parameters around preset "
            f"'{r.preset or 'default'}', SD {r.refine:g} (log units)"
        )
    return lines


def parameter_rows(r) -> list[list[str]]:
    """One row of text cells per parameter, under :data:`PARAMETER_COLUMNS`."""
    rows = []
    for e in r.estimates:
        if e.vary:
            rel = e.stderr / abs(e.value) if e.value else math.inf
            flags = ",".join(
                f
                for f, on in (
                    ("undetermined", e.flagged),
                    ("other optima", e.ambiguous),
                    ("at bound", e.at_bound),
                )
                if on
            )
            rows.append(
                [
                    e.name,
                    _num(e.value),
                    _num(e.stderr, 3),
                    f"{rel:.1%}" if math.isfinite(rel) else "inf",
                    f"[{_num(e.lower95, 4)}, {_num(e.upper95, 4)}]",
                    e.unit,
                    flags,
                ]
            )
        else:
            rows.append([e.name, _num(e.value), "-", "-", "fixed", e.unit, ""])
    return rows


#: Headings of :func:`parameter_rows`.
PARAMETER_COLUMNS = ["name", "value", "stderr", "rel", "95 % interval", "unit", "flags"]


def fit_text(r) -> str:
    """The readable report of a FitResult ``r`` (``str(result)``)."""
    out = ["[[Fit]]"] + ["    " + line for line in _header_lines(r)]
    out.append("[[Goodness of fit]]")
    for g in r.goodness:
        out.append(
            f"    {g.response}: fit {g.fit_percent:.2f} %, R^2 {g.r_squared:.5f}, "
            f"RMSE {_num(g.rmse, 4)} {g.unit}, max error {_num(g.max_error, 4)}; peak data "
            f"{g.peak_frequency_data_hz:.3g} Hz {g.peak_value_data:.4g}, model "
            f"{g.peak_frequency_model_hz:.3g} Hz {g.peak_value_model:.4g}"
        )
    c = r.criteria
    out += [
        "[[Statistics]]",
        f"    points {c.points}, free parameters {c.free_parameters}",
        f"    chi-square {_num(c.chi_square)}, reduced chi-square {_num(c.reduced_chi_square)}",
        f"    AIC {c.aic:.3f}, AICc {_num(c.aicc, 7)}, BIC {c.bic:.3f}",
        "[[Parameters]]",
    ]
    rows = [PARAMETER_COLUMNS] + parameter_rows(r)
    widths = [max(len(row[i]) for row in rows) for i in range(len(PARAMETER_COLUMNS))]
    for row in rows:
        out.append("    " + "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)))
    ident = r.identifiability
    out += ["[[Identifiability]]", f"    {ident.summary}"]
    for d in ident.undetermined:
        out.append(
            f"    undetermined: {d.description} (singular value {d.singular_value:.3g}, "
            f"SD {_num(d.log_stderr, 3)} in log units)"
        )
    strong = _strong_correlations(r)
    if strong:
        out.append("[[Correlations]] (|r| > 0.9)")
        out += [f"    C({a}, {b}) = {v:+.3f}" for a, b, v in strong]
    if r.bootstrap is not None:
        b = r.bootstrap
        out.append(
            f"[[Bootstrap]] {b.replicates} replicates (seed {b.seed}), "
            f"{b.converged_fraction:.0%} converged; percentile 95 % intervals"
        )
        out += [f"    {n}: [{_num(lo, 4)}, {_num(hi, 4)}]" for n, (lo, hi) in b.intervals.items()]
    return "\n".join(out)


def _strong_correlations(r, threshold: float = 0.9):
    names, corr = r.free_names, r.correlation
    return [
        (names[i], names[j], float(corr[i, j]))
        for i in range(len(names))
        for j in range(i + 1, len(names))
        if math.isfinite(corr[i, j]) and abs(corr[i, j]) > threshold
    ]


def fit_html(r) -> str:
    """The report of a FitResult ``r`` as an HTML fragment (a notebook's rendering)."""
    header = "".join(f"<p>{html.escape(line)}</p>" for line in _header_lines(r))
    goodness = html_table(
        ["response", "fit %", "R^2", "RMSE", "max error", "peak data (Hz)", "peak model (Hz)"],
        [
            [
                g.response,
                f"{g.fit_percent:.2f}",
                f"{g.r_squared:.5f}",
                _num(g.rmse, 4),
                _num(g.max_error, 4),
                f"{g.peak_frequency_data_hz:.3g}",
                f"{g.peak_frequency_model_hz:.3g}",
            ]
            for g in r.goodness
        ],
    )
    c = r.criteria
    stats = html_table(
        ["points", "free", "chi-square", "reduced", "AIC", "AICc", "BIC"],
        [
            [
                c.points,
                c.free_parameters,
                _num(c.chi_square),
                _num(c.reduced_chi_square),
                f"{c.aic:.3f}",
                _num(c.aicc, 7),
                f"{c.bic:.3f}",
            ]
        ],
    )
    ident = r.identifiability
    undetermined = "".join(f"<li>{html.escape(d.description)}</li>" for d in ident.undetermined)
    return (
        f"<div class='seatfit-fit'><h4>seatfit fit</h4>{header}{goodness}{stats}"
        f"{html_table(PARAMETER_COLUMNS, parameter_rows(r))}"
        f"<p>Identifiability: {html.escape(ident.summary)}</p><ul>{undetermined}</ul></div>"
    )
