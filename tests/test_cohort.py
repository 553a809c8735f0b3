"""Cohort fits: equal to single fits bit for bit, population statistics that cover the
generating population, identical files from local processes and a Dask cluster,
resuming after a kill, retrying after a worker dies, and failures listed, not fatal.

The cohort: 12 subjects of the 4 DOF model, the masses those of the default set (60 kg)
and each stiffness and damper the default set's value times ``exp(SPREAD z)`` (z
standard normal, seeded); seat-to-head transmissibility and apparent mass at 100
frequencies with 1 % noise; fitted with the masses fixed (``--fix 'm_*'``). With every
mass free as well, these two curves in 0.5-20 Hz determine only 9-10 of the 12
directions (tried: most masses come out undetermined, some fits end in other optima), so
there would be little population to check. Few starts keep it quick.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from seatfit import datasets, models
from seatfit.cli import main
from seatfit.fitting import cohort, fit

SUBJECTS = 12
SPREAD = 0.1
NOISE = 0.01
POINTS = 100
SEED = 14
RESPONSES = ("stht", "apparent_mass")
STARTS = 8
FIX = ("m_*",)
ARGS = ("--models", "4dof,2dof", "--response", ",".join(RESPONSES), "--starts", str(STARTS),
        "--fix", FIX[0])  # fmt: skip


def make_subjects(folder: Path) -> tuple[list[str], dict[str, dict[str, float]]]:
    """The 12 subject files and each one's true parameters."""
    model = models.load("4dof")
    center = model.default_parameters()
    rng = np.random.default_rng(SEED)
    frequency_hz = np.linspace(0.5, 20.0, POINTS)
    paths, truth = [], {}
    for i in range(SUBJECTS):
        name = f"s{i + 1:02d}"
        z = rng.standard_normal(len(center))
        values = {
            n: v * math.exp(SPREAD * zi) if n[0] in "kc" else v
            for (n, v), zi in zip(center.items(), z, strict=True)
        }
        d = datasets.synthesize(
            model, values, frequency_hz, responses=RESPONSES, noise=NOISE, seed=SEED + i, name=name
        )
        d = replace(d, metadata=replace(d.metadata, extra={"subject": name}))
        paths.append(str(datasets.write(d, folder / f"{name}.csv")))
        truth[name] = values
    return paths, truth


@pytest.fixture(scope="module")
def subjects(tmp_path_factory):
    return make_subjects(tmp_path_factory.mktemp("subjects"))


@pytest.fixture(scope="module")
def reference(subjects, tmp_path_factory):
    """An uninterrupted CLI run in this process (one worker): the folder to compare with."""
    out = tmp_path_factory.mktemp("reference") / "out"
    assert main(["cohort", *subjects[0], *ARGS, "--workers", "1", "--out", str(out)]) == 0
    return out


def folder_bytes(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def read_csv(path: Path) -> list[dict[str, str]]:
    import csv

    with path.open(encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))


# ------------------------------------------------------------------ results


def test_fits_equal_single_fits_bit_for_bit(subjects, reference, tmp_path):
    paths, _ = subjects
    for path in paths:
        label = Path(path).stem
        single = fit("4dof", path, responses=RESPONSES, starts=STARTS, fix=list(FIX))
        single.save(tmp_path / label / "fit.json")
        saved = (reference / label / "4dof" / "fit.json").read_bytes()
        assert saved == (tmp_path / label / "fit.json").read_bytes(), label
    # ... and the file `seatfit fit` writes, for one of them.
    out = tmp_path / "cli"
    assert main(["fit", paths[0], "4dof", "--response", ",".join(RESPONSES),
                 "--starts", str(STARTS), "--fix", FIX[0], "--out", str(out)]) == 0  # fmt: skip
    assert (out / "fit.json").read_bytes() == (reference / "s01" / "4dof" / "fit.json").read_bytes()


def test_population_mean_covers_the_generating_mean(subjects, reference):
    center = models.load("4dof").default_parameters()
    rows = [r for r in read_csv(reference / "population.csv") if r["model"] == "4dof"]
    assert [r["parameter"] for r in rows] == list(center)
    table = [r for r in read_csv(reference / "cohort.csv") if r["model"] == "4dof"]
    determined = [r for r in rows if int(r["n"]) >= 2]
    for row in rows:
        counted = sum(int(row[k]) for k in ("n", "undetermined", "fixed", "unconverged"))
        assert counted == SUBJECTS
        assert (int(row["fixed"]) == SUBJECTS) == row["parameter"].startswith("m_")
    # Every stiffness and damper is determined on most subjects.
    assert len(determined) == 8 and all(int(r["n"]) >= 9 for r in determined)
    for row in determined:
        name, n = row["parameter"], int(row["n"])
        # The statistics are those of the cohort table's determined, converged values.
        values = np.array(
            [float(r[name]) for r in table
             if r["success"] == "true" and "undetermined" not in r[f"{name}_flags"]]
        )  # fmt: skip
        mean, sd = float(row["mean"]), float(row["sd"])
        assert values.size == n
        assert mean == pytest.approx(values.mean(), rel=1e-12)
        assert sd == pytest.approx(values.std(ddof=1), rel=1e-12)
        half = scipy.stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n)
        assert float(row["mean_lower95"]) == pytest.approx(mean - half, rel=1e-12)
        assert float(row["mean_upper95"]) == pytest.approx(mean + half, rel=1e-12)
        # Each parameter is log-normal around the default value, so its population mean
        # is center exp(SPREAD^2 / 2). Each 95 % interval covers it with probability
        # 0.95 (the fitted values include each fit's error, and so does their SD), but
        # all 8 at once only with 0.95^8 = 0.66: the intervals checked are the 95 %
        # intervals of the family (Bonferroni, 0.05 / 8 each), from the same n, mean, sd.
        expected = center[name] * math.exp(SPREAD**2 / 2)
        family = scipy.stats.t.ppf(1 - 0.025 / len(determined), n - 1) * sd / math.sqrt(n)
        assert abs(mean - expected) <= family, (name, mean, expected, family)


def test_tables_rank_and_count_wins(subjects, reference):
    rows = read_csv(reference / "cohort.csv")
    assert len(rows) == 2 * SUBJECTS
    by_dataset = {}
    for r in rows:
        by_dataset.setdefault(r["dataset"], []).append(r)
    assert sorted(by_dataset) == [f"s{i:02d}" for i in range(1, 13)]
    firsts = {}
    for pair in by_dataset.values():
        best = min(pair, key=lambda r: float(r["aicc"]))
        assert best["rank"] == "1" and float(best["delta_aicc"]) == 0.0
        firsts[best["model"]] = firsts.get(best["model"], 0) + 1
    wins = {r["model"]: r for r in read_csv(reference / "wins.csv")}
    for model in ("4dof", "2dof"):
        assert int(wins[model]["first"]) == firsts.get(model, 0)
        assert int(wins[model]["datasets"]) == SUBJECTS
    # Data made by the 4 DOF model: it wins on every subject.
    assert firsts == {"4dof": SUBJECTS}
    assert read_csv(reference / "errors.csv") == []


# ------------------------------------------------------------------ execution


@pytest.fixture(scope="module")
def cluster():
    import distributed  # the dev extra installs it (seatfit[cluster])

    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as local,
        distributed.Client(local.scheduler_address, set_as_default=False) as client,
    ):
        yield local, client


def api_options():
    return dict(models=["4dof", "2dof"], responses=RESPONSES, starts=STARTS, fix=list(FIX))


def test_cluster_run_gives_identical_files(subjects, reference, cluster, tmp_path):
    local, _ = cluster
    out = tmp_path / "cluster"
    result = cohort(subjects[0], out=out, scheduler=local.scheduler_address, **api_options())
    assert result.fitted == 2 * SUBJECTS and result.reused == 0
    made = folder_bytes(out)
    expected = {k: v for k, v in folder_bytes(reference).items() if k != "report.html"}
    assert made.keys() == expected.keys()
    assert all(made[k] == expected[k] for k in made), [k for k in made if made[k] != expected[k]]


def test_killed_worker_has_its_task_retried(subjects, reference, cluster, tmp_path):
    local, client = cluster
    before = client.run(os.getpid)
    victim = sorted(before.values())[0]
    killed = []

    def kill_once(done, total):
        if done >= 3 and not killed:
            os.kill(victim, signal.SIGKILL)
            killed.append(done)

    out = tmp_path / "cluster"
    cohort(subjects[0], out=out, scheduler=local.scheduler_address, progress=kill_once,
           **api_options())  # fmt: skip
    assert killed and killed[0] < 2 * SUBJECTS
    assert victim not in client.run(os.getpid).values()  # the nanny started a new one
    made = folder_bytes(out)
    expected = {k: v for k, v in folder_bytes(reference).items() if k != "report.html"}
    assert made == expected


def test_run_killed_midway_resumes_without_redoing(subjects, reference, tmp_path, capsys):
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "seatfit.cli", "cohort", *subjects[0], *ARGS,
               "--workers", "1", "--out", str(out)]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    try:
        while len(list(out.glob("*/*/task.json"))) < SUBJECTS:  # half of the 24 tasks
            assert process.poll() is None, "the run ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.01)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    finished = sorted(out.glob("*/*/task.json"))
    assert SUBJECTS <= len(finished) < 2 * SUBJECTS
    assert not (out / "cohort.csv").exists()
    stamps = {p: (p.stat().st_ino, p.stat().st_mtime_ns) for t in finished
              for p in (t, t.parent / "fit.json")}  # fmt: skip
    capsys.readouterr()
    assert main(["cohort", *subjects[0], *ARGS, "--workers", "1", "--out", str(out)]) == 0
    told = capsys.readouterr().out
    assert f"{2 * SUBJECTS - len(finished)} fitted, {len(finished)} reused" in told
    assert {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in stamps} == stamps
    assert folder_bytes(out) == folder_bytes(reference)


def test_local_worker_processes_give_identical_files(subjects, reference, tmp_path):
    """Two local worker processes, both killed when the first result arrives: the pool
    is started again, the unfinished tasks resubmitted, and the files are the same."""
    killed = []

    def kill_workers(done, total):
        if done == 1 and not killed:
            for child in multiprocessing.active_children():
                os.kill(child.pid, signal.SIGKILL)
                killed.append(child.pid)

    out = tmp_path / "workers"
    options = {**api_options(), "models": ["4dof"]}
    result = cohort(subjects[0][:3], out=out, workers=2, progress=kill_workers, **options)
    assert killed and result.fitted == 3
    made = folder_bytes(out)
    for key, data in made.items():
        if key.count("/") == 2:  # <dataset>/<model>/{fit,task}.json
            assert data == (reference / key).read_bytes(), key
    assert sorted(k for k in made if k.count("/") == 2) == sorted(
        f"s0{i}/4dof/{name}" for i in (1, 2, 3) for name in ("fit.json", "task.json")
    )
