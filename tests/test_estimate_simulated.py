"""Curves estimated from simulated recordings agree with the models' exact responses
within their predicted random error, and the estimators behave as theory says.

Recordings: each bundled model integrated in the time domain under band-limited
random seat acceleration (``recording_sim.py``), 200 Hz, 90 s (44 averages of 4 s at
0.25 Hz resolution), white noise of 30 % of each output's rms on every output channel.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
from recording_sim import SAMPLE_RATE_HZ, recording

from seatfit import datasets, models

DURATION_S = 90.0
OUTPUT_NOISE = 0.3
SEEDS = (0, 1)


def _z_scores(model, dataset) -> np.ndarray:
    """(estimate - exact) / predicted SD of every segment's modulus and the apparent mass."""
    theta = model.default_parameters()
    h = model.response(theta, dataset.frequency_hz, "transmissibility")
    am = model.response(theta, dataset.frequency_hz, "apparent_mass")
    z = []
    for i, segment in enumerate(model.segments):
        r = dataset.response("stht" if segment == "head" else f"tr_{segment}")
        z.append((r.modulus - np.abs(h[:, i])) / r.std)
    r = dataset.response("apparent_mass")
    z.append((r.modulus - np.abs(am)) / r.std)
    return np.concatenate(z)


@pytest.fixture(scope="module")
def z_scores():
    out = {}
    for name in models.available():
        model = models.load(name)
        for seed in SEEDS:
            rec = recording(model, DURATION_S, seed, output_noise=OUTPUT_NOISE)
            estimated = datasets.estimate(rec, platform_mass_kg=0.0)
            assert estimated.frequency_hz[0] == 0.5 and estimated.frequency_hz[-1] == 20.0
            assert estimated.metadata.extra["estimate"]["averages"] == 44
            out[name, seed] = _z_scores(model, estimated)
    return out


@pytest.mark.parametrize("name", models.available())
def test_every_segment_within_three_standard_errors(z_scores, name):
    for seed in SEEDS:
        z = z_scores[name, seed]
        # A calibrated error puts 99.7 % within 3 SE; the issue asks for >= 95 %.
        assert np.mean(np.abs(z) < 3.0) >= 0.95, (name, seed, np.sort(np.abs(z))[-10:])


def test_predicted_error_is_calibrated(z_scores):
    z = np.concatenate(list(z_scores.values()))
    inside = float(np.mean(np.abs(z) < 1.96))
    # 95 % for a calibrated error (a little less: overlapping Hann segments are slightly
    # correlated, ~3 % more error than the formula says); the band is 85-99 %.
    assert 0.85 <= inside <= 0.99, inside
    # No bias beyond the sampling of ~5,600 points (|mean z| < 5 / sqrt(N / 2), the
    # points of adjacent bins being correlated by the window).
    assert abs(z.mean()) < 5 / np.sqrt(z.size / 2), z.mean()


def test_pure_delay_gives_a_negative_linear_phase():
    rng = np.random.default_rng(3)
    n = 7
    signal = rng.standard_normal(int(60 * SAMPLE_RATE_HZ) + n)
    x, y = signal[n:], signal[:-n]  # y lags x by n samples
    rec = datasets.Recording(SAMPLE_RATE_HZ, x, {"head": y})
    d = datasets.estimate(rec)
    r = d.response("stht")
    phase_deg = np.unwrap(r.phase_deg, period=360.0)
    expected_deg = np.degrees(-2 * np.pi * d.frequency_hz * n / SAMPLE_RATE_HZ)
    # The delay is 1.75 % of a 4 s segment: the part of y whose x falls outside the
    # segment looks like noise (coherence ~0.965), so each point has a random phase
    # error of about the modulus's relative error, std / modulus radians.
    phase_sd_deg = np.degrees(r.std / r.modulus)
    assert np.all(np.abs(phase_deg - expected_deg) < 4 * phase_sd_deg)
    # The slope of the phase gives the delay: -360 n / fs degrees per Hz.
    slope = np.polyfit(d.frequency_hz, phase_deg, 1)[0]
    assert abs(-slope * SAMPLE_RATE_HZ / 360 - n) < 0.01 * n, slope


def test_coherence_is_scipy_coherence_and_h1_over_h2():
    model = models.load("2dof")
    rec = recording(model, 40.0, 5, output_noise=0.5, force=False)
    h1 = datasets.estimate(rec, estimator="h1")
    h2 = datasets.estimate(rec, estimator="h2")
    record = h1.metadata.extra["estimate"]
    f, g2 = scipy.signal.coherence(
        rec.seat_acceleration_m_s2,
        rec.accelerations_m_s2["head"],
        fs=SAMPLE_RATE_HZ,
        window="hann",
        nperseg=record["segment_samples"],
        noverlap=record["overlap_samples"],
        detrend="linear",
    )
    band = (f >= 0.5) & (f <= 20.0)
    np.testing.assert_allclose(record["coherence"]["stht"], g2[band], rtol=1e-12)
    np.testing.assert_allclose(
        h1.response("stht").modulus / h2.response("stht").modulus, g2[band], rtol=1e-12
    )


def test_input_noise_biases_h1_low_and_not_h2():
    model = models.load("4dof")
    level = 0.5
    noisy = recording(model, DURATION_S, 8, input_noise=level, force=False)
    theta = model.default_parameters()
    exact = None
    for estimator in ("h1", "h2"):
        d = datasets.estimate(noisy, estimator=estimator)
        if exact is None:
            exact = np.abs(model.response(theta, d.frequency_hz)[:, model.segment_index("head")])
            # Theory: H1 = H G_xx / (G_xx + G_nn). The input noise is white with variance
            # level² G_rms² over 0-100 Hz, the seat signal spread over about 0.2-30 Hz:
            # G_nn / G_xx ~ level² x 29.8 / 100 = 0.0745 in the band's middle.
            clean = recording(model, DURATION_S, 8, force=False).seat_acceleration_m_s2
            common = dict(fs=SAMPLE_RATE_HZ, nperseg=800, detrend="linear")
            f, gxx = scipy.signal.welch(clean, **common)
            gnn = level**2 * np.mean(clean**2) * 2 / SAMPLE_RATE_HZ
            band = (f >= 0.5) & (f <= 20.0)
            factor = gxx[band] / (gxx[band] + gnn)
        ratio = d.response("stht").modulus / exact
        if estimator == "h1":
            assert np.median(ratio) < 0.95
            np.testing.assert_allclose(np.median(ratio / factor), 1.0, atol=0.01)
        else:
            # Unbiased: the median ratio within 1 % (its random error is ~0.3 %).
            assert abs(np.median(ratio) - 1) < 0.01, np.median(ratio)
