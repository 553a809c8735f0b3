"""The ISO 5982:2001 idealised mean seat-to-head transmissibility (Annex C, Table C.1).

Seated adults, no backrest, 49-93 kg, vertical vibration of 1-5 m/s² rms over
0.5-20 Hz. The standard gives the curve as a rational function of ``s = j f`` with
``f`` in Hz (not rad/s):

    H(s) = K (s² + A1 s + B1)(s² + A2 s + B2)(s² + A3 s + B3)
             / ((s² + C1 s + D1)(s² + C2 s + D2)(s² + C3 s + D3)(s² + C4 s + D4))

The coefficients below are transcribed from a public implementation that states it
checked them against the standard's Table 3 (1.45 at 4 Hz, 1.47 at 5 Hz, within
0.05); they were **not** checked against the standard's text here. This evaluation
gives H(0) = 1.000 (K B1 B2 B3 / (D1 D2 D3 D4) = 1.0000), 1.472 at 4 Hz, 1.465 at 5 Hz
and 0.495 at 20 Hz.
"""

from __future__ import annotations

import numpy as np

#: Gain K (dimensionless).
K = 275.0
#: Numerator coefficients: s² + A_i s + B_i (A in Hz, B in Hz²).
A = (13.16, 4.24, 3.62)
B = (149.65, 38.0, 9.83)
#: Denominator coefficients: s² + C_j s + D_j (C in Hz, D in Hz²).
C = (28.21, 10.69, 3.67, 3.78)
D = (324.0, 121.0, 30.25, 12.96)

SOURCE = "ISO 5982:2001, Annex C, Table C.1 (idealised mean seat-to-head transmissibility)"


def iso5982_stht(frequency_hz) -> np.ndarray:
    """The complex ISO 5982 seat-to-head transmissibility (dimensionless) at
    ``frequency_hz`` (Hz, any shape), ``s = j f``."""
    s = 1j * np.asarray(frequency_hz, dtype=np.float64)
    numerator = K * np.prod([s**2 + a * s + b for a, b in zip(A, B, strict=True)], axis=0)
    denominator = np.prod([s**2 + c * s + d for c, d in zip(C, D, strict=True)], axis=0)
    return numerator / denominator


def coefficients() -> dict:
    """The coefficients as plain data (for the dataset's metadata)."""
    return {"K": K, "A": list(A), "B": list(B), "C": list(C), "D": list(D)}
