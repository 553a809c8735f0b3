"""Simulated laboratory recordings: a bundled model integrated in the time domain.

In coordinates relative to the seat, y = z - z0, the equations of motion
``M z'' + C z' + K z = kb z0 + cb z0'`` become ``M y'' + C y' + K y = -M 1 a0`` (each
row of K and C sums to its seat link, kb and cb), with the seat acceleration a0 as the
input; each segment's absolute acceleration is ``z'' = -M^-1 (K y + C y')`` and the
force under the seat (the body's share) ``sum_i m_i z_i''``. The state space is
discretised with a first-order hold (``scipy.signal.cont2discrete``) at
:data:`SIMULATION_RATE_HZ` and run by ``scipy.signal.dlsim``; every
:data:`DECIMATE`-th sample is kept. The hold makes the sampled response that of the
piecewise-linear input, H(f) sinc²(f / f_sim): 0.13 % low at 20 Hz for 1 kHz.

The seat acceleration is white Gaussian noise band-limited to 0.2-30 Hz (4th-order
Butterworth, zero phase), 1 m/s² rms, from ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from seatfit import datasets, models

SIMULATION_RATE_HZ = 1000.0
DECIMATE = 5
SAMPLE_RATE_HZ = SIMULATION_RATE_HZ / DECIMATE
BAND_HZ = (0.2, 30.0)


def seat_acceleration(samples: int, rng) -> np.ndarray:
    """Band-limited random seat acceleration (m/s², 1 rms) at the simulation rate."""
    sos = scipy.signal.butter(4, BAND_HZ, btype="bandpass", fs=SIMULATION_RATE_HZ, output="sos")
    a = scipy.signal.sosfiltfilt(sos, rng.standard_normal(samples))
    return a / np.sqrt(np.mean(a**2))


def simulate(model, duration_s: float, seed: int, theta=None):
    """``(seat acceleration, segment accelerations (N, n), body force (N,))`` sampled at
    :data:`SAMPLE_RATE_HZ`, in m/s² and N, for ``duration_s`` seconds after a 5 s
    run-in (the transient decays by ~1e-20 in that time)."""
    model = models.load(model) if isinstance(model, str) else model
    theta = model.vector(model.default_parameters() if theta is None else theta)
    M, K, C, _, _ = model.matrices(theta)
    n = model.dof
    inv_m = 1.0 / np.diag(M)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-inv_m[:, None] * K, -inv_m[:, None] * C]])
    b = np.concatenate([np.zeros(n), -np.ones(n)])[:, None]
    c = np.hstack([-inv_m[:, None] * K, -inv_m[:, None] * C])
    d = np.zeros((n, 1))
    system = scipy.signal.cont2discrete((a, b, c, d), 1.0 / SIMULATION_RATE_HZ, method="foh")
    run_in = int(5.0 * SIMULATION_RATE_HZ)
    total = run_in + int(duration_s * SIMULATION_RATE_HZ)
    rng = np.random.default_rng(seed)
    a0 = seat_acceleration(total, rng)
    _, z_dd, _ = scipy.signal.dlsim(system, a0[:, None])
    keep = slice(run_in, None, DECIMATE)
    x, body = a0[keep], z_dd[keep]
    force = body @ np.diag(M)
    return x, body, force


def recording(
    model,
    duration_s: float,
    seed: int,
    *,
    output_noise: float = 0.0,
    input_noise: float = 0.0,
    platform_mass_kg: float = 0.0,
    name: str = "simulated",
    force: bool = True,
) -> datasets.Recording:
    """A :class:`~seatfit.datasets.Recording` of ``model``: every segment's acceleration
    (and the seat force with a plate of ``platform_mass_kg``), with white Gaussian
    noise of ``output_noise`` times each output's rms added to each output channel and
    ``input_noise`` times the input's rms to the recorded seat acceleration."""
    model = models.load(model) if isinstance(model, str) else model
    x, body, body_force = simulate(model, duration_s, seed)
    rng = np.random.default_rng(seed + 10_000)

    def noisy(v, level):
        return v + level * np.sqrt(np.mean(v**2)) * rng.standard_normal(v.size)

    parts = {s: noisy(body[:, i], output_noise) for i, s in enumerate(model.segments)}
    seat_force = body_force + platform_mass_kg * x
    return datasets.Recording(
        sample_rate_hz=SAMPLE_RATE_HZ,
        seat_acceleration_m_s2=noisy(x, input_noise),
        accelerations_m_s2=parts,
        seat_force_n=noisy(seat_force, output_noise) if force else None,
        metadata=datasets.Metadata(name=name, synthetic=True),
    )


def write_csv(path, rec: datasets.Recording, *, time_column: bool = True) -> None:
    """Write a recording CSV as a laboratory would (time column, 10 digits)."""
    columns = {}
    if time_column:
        columns["time_s"] = np.arange(rec.samples) / rec.sample_rate_hz
    columns["seat_acceleration_m_s2"] = rec.seat_acceleration_m_s2
    for part, values in rec.accelerations_m_s2.items():
        columns[f"{part}_acceleration_m_s2"] = values
    if rec.seat_force_n is not None:
        columns["seat_force_n"] = rec.seat_force_n
    lines = [] if time_column else [f"# sample_rate_hz = {rec.sample_rate_hz!r}"]
    lines.append(",".join(columns))
    rows = np.column_stack(list(columns.values()))
    lines += [",".join(f"{v:.10g}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
