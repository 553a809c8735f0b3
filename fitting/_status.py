"""The status codes of a least-squares run, as the engines use them (``_status.FTOL``).

They are defined with the results that record them (``seatfit/results/_status.py``),
so that reading a result needs no engine.
"""

from seatfit.results._status import *  # noqa: F403
