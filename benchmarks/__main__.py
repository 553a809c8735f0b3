import sys

from seatfit.benchmarks import main

sys.exit(main())
