"""The bundled datasets in ``datasets/library/`` and the code that makes them.

Every bundled file is the output of :func:`build_library`; a test regenerates the
library and compares bytes, so the files are provably what this code makes. After a
deliberate change, rewrite them with
``python -c "import seatfit.datasets as d; d.build_library()"``.

* ``synthetic_<model>`` for each shipped model: default parameters (60 kg), 100
  points at 0.5-20 Hz, seat-to-head transmissibility and apparent mass with 2 %
  noise (see :func:`~seatfit.datasets.synthesize`), fixed seeds.
* ``demo``: a synthetic group mean of 12 simulated subjects from the reference model
  ``demo_5dof.toml`` (next to the data, not one of the ranked models): each subject's
  parameters are the reference values times a body-size factor ``exp(0.12 z)``
  common to all its parameters and an individual factor ``exp(0.15 z_p)`` per
  parameter, plus 3 % measurement noise; then the point-wise mean and standard
  deviation (:func:`~seatfit.datasets.combine`), 0.5-20 Hz every 0.25 Hz.
* ``iso5982_stht_mean``: the ISO 5982:2001 idealised mean seat-to-head
  transmissibility (``_iso5982.py``), modulus and phase, 0.5-20 Hz every 0.25 Hz; the
  only bundled curve that is not synthetic (and has no ``std``: fits weight it
  uniformly).
* the bundled cohort ``demo_subjects`` (``library/demo_subjects/``): those 12
  subjects, one file each (``subject_01`` ... ``subject_12``), their truth in
  ``[truth]`` and ``[extra] subject``; ``seatfit cohort demo_subjects`` fits them.

Values are rounded to 9 significant digits before writing: far below the noise, and
enough to make the bytes the same on every platform (the model's floating-point
results may differ in the last bits between CPUs).
"""

from __future__ import annotations

import math
from dataclasses import replace
from difflib import get_close_matches
from functools import cache
from pathlib import Path

import numpy as np

from seatfit._errors import DatasetError
from seatfit.datasets._combine import combine
from seatfit.datasets._dataset import Dataset, Response
from seatfit.datasets._files import read, write
from seatfit.datasets._iso5982 import SOURCE as ISO5982_SOURCE
from seatfit.datasets._iso5982 import coefficients as iso5982_coefficients
from seatfit.datasets._iso5982 import iso5982_stht
from seatfit.datasets._metadata import Metadata
from seatfit.datasets._synth import GENERATOR, synthesize

LIBRARY = Path(__file__).parent / "library"
SYNTHETIC_SEEDS = {"2dof": 2, "4dof": 4, "7dof": 7, "11dof": 11}
SYNTHETIC_NOISE = 0.02
DEMO_MODEL = "demo_5dof.toml"
DEMO_SUBJECTS = 12
DEMO_SEED = 2012
DEMO_NOISE = 0.03
DEMO_BODY_SIZE_LOG_SD = 0.12
DEMO_SPREAD_LOG_SD = 0.15
ISO5982_NAME = "iso5982_stht_mean"
DIGITS = 9
#: The bundled cohort of the demo's subjects: ``library/demo_subjects/subject_NN.csv``.
DEMO_COHORT = "demo_subjects"


def available() -> tuple[str, ...]:
    """Names of the bundled datasets: ``demo``, ``synthetic_<model>`` by DOF, then the
    reference curves (``iso5982_stht_mean``)."""
    names = [p.stem for p in LIBRARY.glob("*.csv")]
    order = {"demo": 0, "synthetic": 1}
    return tuple(sorted(names, key=lambda n: (order.get(n.split("_")[0], 2), len(n), n)))


@cache
def load(name: str) -> Dataset:
    """A bundled dataset by name (see :func:`available`)."""
    if name not in available():
        close = get_close_matches(str(name), available(), n=1)
        hint = f"did you mean '{close[0]}'? " if close else ""
        raise DatasetError(
            f"no bundled dataset '{name}'",
            fix=f"{hint}use one of: {', '.join(available())}; read a file with "
            "seatfit.datasets.read(path)",
        )
    return read(LIBRARY / f"{name}.csv")


def _rounded(dataset: Dataset) -> Dataset:
    def r(values):
        return np.array([float(f"{v:.{DIGITS}g}") for v in values])

    responses = [response._map(lambda _, v: r(v)) for response in dataset.responses]
    note = f"values rounded to {DIGITS} significant digits (identical files on every platform)"
    return Dataset(
        r(dataset.frequency_hz), tuple(responses), dataset.metadata, (*dataset.history, note)
    )


def synthetic_dataset(model_name: str) -> Dataset:
    """The bundled ``synthetic_<model_name>`` dataset, as built (before writing)."""
    frequency_hz = np.linspace(0.5, 20.0, 100)
    seed = SYNTHETIC_SEEDS[model_name]
    data = synthesize(model_name, None, frequency_hz, noise=SYNTHETIC_NOISE, seed=seed)
    return _rounded(data)


def demo_subjects() -> list[Dataset]:
    """The 12 simulated subjects behind ``demo`` (unrounded; see the module docstring)."""
    from seatfit import models

    reference = models.load(LIBRARY / DEMO_MODEL)
    center = reference.default_parameters()
    frequency_hz = np.arange(0.5, 20.0 + 1e-9, 0.25)
    rng = np.random.default_rng(DEMO_SEED)
    subjects = []
    for i in range(DEMO_SUBJECTS):
        # math.exp (the C library's), one value at a time: numpy's exp takes SIMD paths
        # that differ in the last bit between CPUs (AVX2, AVX-512), and the shipped
        # files must regenerate exactly on any machine.
        body = math.exp(DEMO_BODY_SIZE_LOG_SD * rng.standard_normal())
        individual = [math.exp(x) for x in DEMO_SPREAD_LOG_SD * rng.standard_normal(len(center))]
        values = {n: v * body * s for (n, v), s in zip(center.items(), individual, strict=True)}
        subjects.append(
            synthesize(
                reference,
                values,
                frequency_hz,
                noise=DEMO_NOISE,
                seed=DEMO_SEED + 1 + i,
                name=f"subject_{i + 1:02d}",
            )
        )
    return subjects


def demo_subject_datasets() -> dict[str, Dataset]:
    """The bundled cohort ``demo_subjects`` by file stem, as built (before writing):
    each subject of :func:`demo_subjects`, its truth's model file named relative to the
    library (as in ``demo``), rounded like every bundled file."""
    out = {}
    for i, subject in enumerate(demo_subjects()):
        truth = {**subject.metadata.truth, "model_file": DEMO_MODEL}
        note = (
            f"Subject {i + 1} of the {DEMO_SUBJECTS} behind the bundled 'demo' group mean "
            "(see its notes); built by seatfit.datasets.build_library."
        )
        metadata = replace(
            subject.metadata,
            source="synthetic (seatfit demo): no person was measured",
            notes=f"{note} {subject.metadata.notes}",
            truth=truth,
            extra={"subject": subject.name},
        )
        out[subject.name] = _rounded(replace(subject, metadata=metadata))
    return out


def demo_dataset() -> Dataset:
    """The bundled ``demo`` dataset, as built (before writing)."""
    from seatfit import models

    reference = models.load(LIBRARY / DEMO_MODEL)
    center = reference.default_parameters()
    group = combine(demo_subjects(), name="demo")
    how = (
        f"Synthetic group mean of {DEMO_SUBJECTS} simulated subjects from the reference "
        f"model {DEMO_MODEL} (5 DOF, not one of the ranked models). Subject parameters: "
        f"reference (60 kg default set) x exp({DEMO_BODY_SIZE_LOG_SD} z) common to all "
        f"parameters (body size) x exp({DEMO_SPREAD_LOG_SD} z_p) per parameter, z from "
        f"numpy default_rng({DEMO_SEED}); each subject's curves with {DEMO_NOISE:g} "
        f"log-normal measurement noise (seed {DEMO_SEED} + subject number); then the mean "
        "and sample standard deviation per point. Built by seatfit.datasets.build_library."
    )
    metadata = replace(
        group.metadata,
        source="synthetic (seatfit demo): no person was measured",
        posture="seated, no backrest (modelled)",
        excitation="any (linear model)",
        notes=how,
        truth={
            "model": reference.name,
            "model_file": DEMO_MODEL,
            "parameters": center,
            "noise": DEMO_NOISE,
            "seed": DEMO_SEED,
            "generator": f"{GENERATOR}; group of subjects as in notes",
            "subjects": DEMO_SUBJECTS,
            "body_size_log_sd": DEMO_BODY_SIZE_LOG_SD,
            "spread_log_sd": DEMO_SPREAD_LOG_SD,
        },
    )
    return _rounded(replace(group, metadata=metadata))


def iso5982_dataset() -> Dataset:
    """The bundled ``iso5982_stht_mean`` dataset, as built (before writing)."""
    frequency_hz = np.arange(0.5, 20.0 + 1e-9, 0.25)
    h = iso5982_stht(frequency_hz)
    coefficients = iso5982_coefficients()
    notes = (
        "Idealised mean seat-to-head transmissibility of ISO 5982:2001, Annex C, Table "
        "C.1: H(s) = K prod_i (s^2 + A_i s + B_i) / prod_j (s^2 + C_j s + D_j), s = j f, "
        f"f in Hz, K = {coefficients['K']}, A = {tuple(coefficients['A'])}, "
        f"B = {tuple(coefficients['B'])}, C = {tuple(coefficients['C'])}, "
        f"D = {tuple(coefficients['D'])}. The coefficients come from a public "
        "implementation that states it checked them against the standard's Table 3 "
        "(1.45 at 4 Hz, 1.47 at 5 Hz, within 0.05); they were NOT checked against the "
        "standard's text here. This evaluation: 1.000 at 0 Hz, 1.472 at 4 Hz, 1.465 at "
        "5 Hz, 0.495 at 20 Hz. Modulus and phase (arg H, degrees) every 0.25 Hz; no "
        "spread is given (the standard's range curves are not bundled). Built by "
        "seatfit.datasets.build_library."
    )
    metadata = Metadata(
        name=ISO5982_NAME,
        source=ISO5982_SOURCE,
        posture="seated, no backrest, feet supported, vertical (z) vibration",
        excitation="1-5 m/s^2 rms vertical seat vibration, 0.5-20 Hz",
        notes=notes,
        synthetic=False,
        extra={
            "population": "seated adults, 49-93 kg (idealised mean values)",
            "frequency_variable": "s = j f, f in Hz",
            "coefficients": coefficients,
            "checked_against_standard_text": False,
        },
    )
    response = Response("transmissibility", "head", np.abs(h), phase_deg=np.degrees(np.angle(h)))
    note = "evaluated from the ISO 5982:2001 Annex C rational function (seatfit.datasets._iso5982)"
    return _rounded(Dataset(frequency_hz, (response,), metadata, (note,)))


def library_datasets() -> dict[str, Dataset]:
    """Every bundled dataset by name, as :func:`build_library` writes them."""
    from seatfit import models

    out = {"demo": demo_dataset()}
    for name in models.available():
        out[f"synthetic_{name}"] = synthetic_dataset(name)
    out[ISO5982_NAME] = iso5982_dataset()
    return out


def build_library(directory: str | Path = LIBRARY) -> tuple[Path, ...]:
    """Write every bundled dataset (CSV + ``.meta.toml``) into ``directory``, and each
    bundled cohort's datasets into ``directory/<cohort>/``."""
    directory = Path(directory)
    written = [write(d, directory / f"{n}.csv") for n, d in library_datasets().items()]
    cohort = directory / DEMO_COHORT
    written += [write(d, cohort / f"{n}.csv") for n, d in demo_subject_datasets().items()]
    return tuple(written)
