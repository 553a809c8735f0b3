"""Measured (or synthetic) frequency-response curves: reading, checking, operations.

>>> from seatfit import datasets
>>> d = datasets.load("demo")                      # a bundled dataset
>>> d.response("stht").modulus                     # (F,) seat-to-head modulus
>>> d = datasets.read("my_data.csv")               # a user's file, validated
>>> datasets.write(d.band(1.0, 16.0), "band.csv")  # + band.meta.toml

Seatfit CSV
-----------
UTF-8 text; comma, semicolon or tab delimited (the first table line decides;
otherwise whitespace). One header row names the columns, then one row per frequency,
strictly increasing. Lines starting with ``#`` are comments; those above the header
may hold TOML metadata (``# subjects = 12``); other comment text is ignored. Column
names (the same names are the variables of a ``.mat`` file):

=============================  ==============================================
``frequency_hz``               frequency in Hz, > 0, strictly increasing (required)
``stht``                       seat-to-head transmissibility modulus (alias ``tr_head``)
``stht_phase_deg``             its phase in degrees
``stht_std``                   standard deviation of the modulus
``stht_lower``, ``stht_upper`` a range of the modulus (both or neither)
``tr_<segment>`` (+ suffixes)  transmissibility of another segment, same suffixes
``apparent_mass_kg``           apparent-mass modulus in kg; ``apparent_mass_phase_deg``,
                               ``apparent_mass_std_kg``, ``apparent_mass_lower_kg``,
                               ``apparent_mass_upper_kg``
``impedance_n_s_per_m``        driving-point impedance modulus in N s/m;
                               ``impedance_phase_deg``, ``impedance_std_n_s_per_m``,
                               ``impedance_lower_n_s_per_m``, ``impedance_upper_n_s_per_m``
=============================  ==============================================

A response needs its modulus column; the others are optional. The writer names the
head curve ``stht``. Rows are located by their *line number in the file* (the first
line is row 1, so with a header at the top the first data row is row 2; comment and
blank lines count too).

Metadata sidecar ``NAME.meta.toml`` next to ``NAME.csv``: ``name``, ``source``,
``subjects`` (integer), ``posture``, ``excitation`` (text, e.g. ``"1.0 m/s^2 rms
random"``), ``notes``, ``synthetic`` (boolean), ``history`` (list of strings), a
``[truth]`` table for synthetic data (``model``, ``noise``, ``seed``, ``generator``
and ``[truth.parameters]`` in SI units) and an ``[extra]`` table for anything else.
Unknown keys are an error (a misspelling would otherwise vanish).

Other inputs
------------
* Digitised export: a ``.csv``/``.txt``/``.tsv``/``.dat`` file *without* a header,
  two columns x (frequency in Hz) and y (``read(..., digitised_key="stht")`` says
  which response), in any order, possibly with repeated x (WebPlotDigitizer). It is
  sorted, the modulus at repeated frequencies averaged, and both noted in
  :attr:`Dataset.history`.
* MATLAB ``.mat`` (the MATLAB 5 format of -v6/-v7 saves; not v4 or v7.3/HDF5): a real
  vector per column name above, plus an optional char variable ``metadata_json`` (the
  sidecar fields as JSON, with ``"history"``). :func:`write_mat` writes this form.

Validation
----------
Every problem raises :class:`~seatfit.DatasetError` naming file, row and column:
unknown or misspelt columns (with the closest valid name), missing columns,
non-numeric or empty cells, ragged rows, NaN/inf, non-positive, repeated or
decreasing frequencies, modulus <= 0 (resampling interpolates the log modulus), negative
standard deviation, lower > upper, fewer than :data:`MIN_POINTS` (5) points, empty
or header-only files, malformed metadata TOML, files that are not what their
extension says. A highest frequency above :data:`RADIANS_LIMIT_HZ` (100 Hz, beyond
the 80 Hz end of the ISO 2631-1 range; a 0-20 Hz curve in rad/s ends at 125.7) gives a
:class:`DatasetWarning`: the column probably holds rad/s. Input files are only read,
never written.

Synthetic data: :func:`synthesize` (noise model in ``seatfit.datasets._synth``).

Curves from time-history recordings (seat and body accelerations, seat force):
:func:`read_recording`, :class:`Recording` (file format in
``seatfit.datasets._recording``) and :func:`estimate` (H1/H2, coherence, random error;
``seatfit.datasets._estimate``).
Bundled cohorts (several datasets under one name): :func:`cohorts`, :func:`load_cohort`.
What a command's data argument names (a bundled name, a file, a folder, a glob):
:func:`expand`, :func:`resolve`, and :func:`resolve_many` for commands of several
datasets. A text that is exactly a bundled name is the bundled dataset even where a
file or folder of that name exists (``./demo`` names that one).
"""

from seatfit.datasets._check import MIN_POINTS, RADIANS_LIMIT_HZ, DatasetWarning
from seatfit.datasets._cohorts import cohort_files, cohorts, load_cohort
from seatfit.datasets._columns import FIELDS, column_name, response_key
from seatfit.datasets._combine import combine
from seatfit.datasets._dataset import Dataset, Response
from seatfit.datasets._estimate import estimate
from seatfit.datasets._files import TEXT_SUFFIXES, read, write
from seatfit.datasets._inputs import DATA_SUFFIXES, DataInput, expand, resolve, resolve_many
from seatfit.datasets._library import LIBRARY, available, build_library, load
from seatfit.datasets._mat import write_mat
from seatfit.datasets._metadata import Metadata
from seatfit.datasets._recording import Recording, read_recording
from seatfit.datasets._synth import GENERATOR, default_frequencies, exact_responses, synthesize
from seatfit.datasets._text import write_table
from seatfit.models import KINDS

__all__ = [
    "DATA_SUFFIXES",
    "FIELDS",
    "GENERATOR",
    "KINDS",
    "LIBRARY",
    "MIN_POINTS",
    "RADIANS_LIMIT_HZ",
    "TEXT_SUFFIXES",
    "DataInput",
    "Dataset",
    "DatasetWarning",
    "Metadata",
    "Recording",
    "Response",
    "available",
    "build_library",
    "cohort_files",
    "cohorts",
    "column_name",
    "combine",
    "default_frequencies",
    "estimate",
    "expand",
    "exact_responses",
    "load",
    "load_cohort",
    "read",
    "read_recording",
    "resolve",
    "resolve_many",
    "write_table",
    "response_key",
    "synthesize",
    "write",
    "write_mat",
]
