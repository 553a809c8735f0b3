"""What the two recovery modules share: their search setting, and the observed AICc and
hold-out ranks of their rankings (hold-out where the ranking has one), kept for the
notes in ``tests/artifacts/`` (not asserted: a smaller model winning on one smooth
curve is a finding)."""

from __future__ import annotations

import json
from pathlib import Path

ARTIFACTS = Path(__file__).parent / "artifacts"
#: One run per fit (a budget of one run is a local fit, with no swap round): from the
#: default set, which generated the data of both modules, so the generating model's
#: fit starts at the truth (4, 7 and 11 DOF also start from 2 DOF's optima, which they
#: contain, ``_nesting.py``). These modules test the ranking's criteria on such fits;
#: how far the global search reaches has its own tests (``test_search*.py``,
#: ``test_fit_protocol.py``). A second, random start would add a swap round of up to
#: 21 runs to each of the 32 fits, for a search that these tests do not judge.
STARTS = 1


def record(name: str, rankings: dict) -> None:
    """The observed AICc and hold-out ranks, for the notes (tests/artifacts/)."""
    observed = {
        label: {
            r["model"]: {
                "fit_percent": r["fit_percent"],
                "aicc": r["aicc"],
                "aicc_rank": r["rank"],
                "holdout_error": r["holdout_error"],
                "holdout_rank": None
                if r["holdout_error"] is None
                else 1 + sum(o["holdout_error"] < r["holdout_error"] for o in ranking.rows),
            }
            for r in ranking.rows
        }
        for label, ranking in rankings.items()
    }
    ARTIFACTS.mkdir(exist_ok=True)
    (ARTIFACTS / name).write_text(json.dumps(observed, indent=1) + "\n")
