"""The benchmark report: machine description, slopes, targets, table and JSON.

JSON (``benchmarks/results/<mode>-<UTC time>.json``, schema ``seatfit.benchmarks``
version 1): ``machine`` (CPU model, cores, platform, package versions, seatfit's git
commit, load average before and after), ``settings``, ``rows`` (one per workload,
model and method; times in s, memory in MiB), ``slopes`` (log-log slopes of seatfit's
time against frequencies, starts and DOF) and ``targets`` (each with the measured
figure and whether it is met).
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from seatfit._io import write_text
from seatfit.fitting._versions import package_versions, source_commit
from seatfit.results import json_ready

SCHEMA = "seatfit.benchmarks"
SCHEMA_VERSION = 2


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    """CPU, cores, platform, versions of the packages that do the work and the git
    commit of seatfit's source (None outside a checkout)."""
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "versions": package_versions(),
        "seatfit_commit": source_commit(),
        "load_average_start": list(os.getloadavg()),
        "openblas_threads_for_baselines": os.environ.get("OPENBLAS_NUM_THREADS"),
    }


def _slope(x, y) -> float:
    """Least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def slopes(rows: list[dict]) -> list[dict]:
    """Log-log slopes of seatfit's median time against frequencies, starts and DOF.

    Frequencies: over every measured count and over the two largest (where fixed
    costs no longer hide the growth). Starts: total multistart time. DOF: time per fit
    of the smallest multistart count, across models.
    """
    out = []
    seatfit = [r for r in rows if r["method"] in ("seatfit", "numpy_fd")]
    for method in ("seatfit", "numpy_fd"):
        for model in sorted({r["model"] for r in seatfit}):
            points = [
                (r["frequencies"], r["median_s"])
                for r in seatfit
                if r["workload"] == "response_jacobian"
                and r["model"] == model
                and r["method"] == method
            ]
            out += _slope_row(points, "frequencies", largest_two=True, method=method, model=model)
    fits = [r for r in rows if r["workload"] == "multistart" and r["method"] == "seatfit"]
    for model in sorted({r["model"] for r in fits}):
        points = [(r["starts"], r["median_s"]) for r in fits if r["model"] == model]
        out += _slope_row(points, "starts", method="seatfit", model=model)
    if fits:
        smallest = min(r["starts"] for r in fits)
        points = [(_dof(r["model"]), r["per_fit_s"]) for r in fits if r["starts"] == smallest]
        out += _slope_row(points, "dof", method="seatfit", starts=smallest)
    return out


def _slope_row(points, against: str, *, largest_two: bool = False, **labels) -> list[dict]:
    """The row of the slope through ``points`` (x, y), sorted, with ``labels``; none
    for fewer than two points. ``largest_two`` adds the slope of the two largest x."""
    if len(points) < 2:
        return []
    x, y = zip(*sorted(points), strict=True)
    row = {"against": against, **labels, "points": list(x), "slope": _slope(x, y)}
    if largest_two:
        row["slope_largest_two"] = _slope(x[-2:], y[-2:])
    return [row]


def _dof(model: str) -> int:
    return int(model.removesuffix("dof"))


def _find(rows, **match):
    for r in rows:
        if all(r.get(k) == v for k, v in match.items()):
            return r
    return None


def targets(rows: list[dict], slope_rows: list[dict]) -> list[dict]:
    """The issue's targets, each with its measured figure (None where not measured)."""
    out = []

    def add(name, goal, measured, met):
        out.append(
            {
                "target": name,
                "goal": goal,
                "measured": measured,
                "met": None if measured is None else bool(met),
            }
        )

    four = _find(rows, workload="multistart", model="4dof", method="seatfit", starts=64)
    lm4 = _find(rows, workload="multistart", model="4dof", method="lmfit", starts=64)
    add(
        "4dof, 64 starts: time per fit vs lmfit leastsq (finite differences)",
        ">= 200 x less",
        None if four is None else four["ratio_to_lmfit"],
        four is not None and four["ratio_to_lmfit"] >= 200,
    )
    add(
        "4dof, 64 starts: best cost vs lmfit's, relative",
        "<= 1e-9",
        None if four is None else four["best_vs_lmfit"],
        four is not None and four["best_vs_lmfit"] <= 1e-9,
    )
    eleven = _find(rows, workload="multistart", model="11dof", method="seatfit", starts=1024)
    add(
        "11dof, 1024 starts: time per fit vs lmfit on 4dof (s)",
        "< lmfit 4dof per fit",
        None if eleven is None or lm4 is None else [eleven["per_fit_s"], lm4["per_fit_s"]],
        eleven is not None and lm4 is not None and eleven["per_fit_s"] < lm4["per_fit_s"],
    )
    frequency = [
        s for s in slope_rows if s["against"] == "frequencies" and s["method"] == "seatfit"
    ]
    worst = max((s["slope_largest_two"] for s in frequency), default=None)
    add(
        "slope of time against frequencies (largest two counts, worst model)",
        "<= 1.1",
        worst,
        worst is not None and worst <= 1.1,
    )
    starts = [s for s in slope_rows if s["against"] == "starts"]
    worst = max((s["slope"] for s in starts), default=None)
    add(
        "slope of time against starts (worst model)",
        "<= 1.1",
        worst,
        worst is not None and worst <= 1.1,
    )
    for label, goal in (("empty", 30.0), ("warm", 10.0)):
        row = _find(rows, workload="cold_start", cache=label, default_workers=True)
        add(
            f"seatfit rank, fresh process, {label} compilation cache (s)",
            f"< {goal:g}",
            None if row is None else row["median_s"],
            row is not None and row["median_s"] < goal,
        )
    peak = max((r["peak_rss_mib"] for r in rows if r["workload"] == "cold_start"), default=None)
    add("seatfit rank peak memory (MiB)", "< 2048", peak, peak is not None and peak < 2048)
    return out


def document(settings: dict, machine_info: dict, rows: list[dict], elapsed_s: float) -> dict:
    slope_rows = slopes(rows)
    info = dict(machine_info, load_average_end=list(os.getloadavg()))
    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "elapsed_s": elapsed_s,
        "machine": info,
        "settings": settings,
        "rows": rows,
        "slopes": slope_rows,
        "targets": targets(rows, slope_rows),
    }


def write(doc: dict, folder: Path) -> Path:
    """Write ``doc`` as ``<folder>/<mode>-<UTC time>.json`` (atomic); returns the path."""
    stamp = doc["created_utc"].replace(":", "").replace("-", "")
    path = Path(folder) / f"{doc['settings']['mode']}-{stamp}.json"
    # fit.json's convention: a non-finite number is "NaN", "Infinity" or "-Infinity";
    # null is a value that was not measured.
    return write_text(path, json.dumps(json_ready(doc), indent=1) + "\n")


# -- table --------------------------------------------------------------------------

_COLUMNS = (
    ("workload", "workload", "{}"),
    ("model", "model", "{}"),
    ("method", "method", "{}"),
    ("n", "size", "{}"),
    ("median", "median_s", None),
    ("spread", "spread", None),
    ("per fit", "per_fit_s", None),
    ("best cost", "best_cost", "{:.10g}"),
    ("at best", "fraction_at_best", "{:.2f}"),
    ("x lmfit", "ratio_to_lmfit", "{:.1f}"),
    ("x scipy", "ratio_to_scipy", "{:.1f}"),
    ("RSS MiB", "peak_rss_mib", "{:.0f}"),
)


def _seconds(value) -> str:
    if value is None:
        return ""
    if value < 1e-3:
        return f"{value * 1e6:.1f} us"
    if value < 1:
        return f"{value * 1e3:.2f} ms"
    return f"{value:.2f} s"


def _cell(row: dict, key: str, fmt) -> str:
    if key == "size":
        if row["workload"] == "response_jacobian":
            return f"F={row['frequencies']}"
        if row["workload"] == "cold_start":
            return f"{row['cache']} cache, {row['workers']} proc"
        if row["workload"] == "step_profile":
            return f"{row['lanes']} lanes"
        if row["workload"] == "cohort":
            return f"{row['datasets']} fits x {row['starts']} st"
        fits = row.get("fits", row.get("starts"))
        return f"{fits}/{row['starts']} st" if fits != row.get("starts") else f"{fits} st"
    if key == "spread":
        return f"{_seconds(row['min_s'])}-{_seconds(row['max_s'])}" if row["repeats"] > 1 else ""
    value = row.get(key)
    if value is None:
        return ""
    return _seconds(value) if fmt is None else fmt.format(value)


def table(doc: dict) -> str:
    """The rows, slopes and targets as plain text."""
    cells = [[title for title, _, _ in _COLUMNS]]
    cells += [[_cell(r, key, fmt) for _, key, fmt in _COLUMNS] for r in doc["rows"]]
    widths = [max(len(row[i]) for row in cells) for i in range(len(_COLUMNS))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    lines.append("")
    for s in doc["slopes"]:
        where = s.get("model", f"{s.get('starts')} starts")
        extra = f", largest two {s['slope_largest_two']:.2f}" if "slope_largest_two" in s else ""
        lines.append(
            f"slope vs {s['against']} ({s['method']}, {where}, at {s['points']}): "
            f"{s['slope']:.2f}{extra}"
        )
    lines.append("")
    for t in doc["targets"]:
        state = {True: "MET", False: "NOT MET", None: "not measured"}[t["met"]]
        measured = t["measured"]
        if isinstance(measured, float):
            measured = f"{measured:.4g}"
        lines.append(f"[{state}] {t['target']}: goal {t['goal']}, measured {measured}")
    m = doc["machine"]
    lines.append("")
    lines.append(
        f"{m['cpu']}, {m['cores']} cores, load {m['load_average_start'][0]:.1f} -> "
        f"{m['load_average_end'][0]:.1f}; "
        + ", ".join(f"{k} {v}" for k, v in m["versions"].items())
        + f"; {doc['elapsed_s']:.0f} s"
    )
    return "\n".join(lines)
