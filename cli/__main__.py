import sys

from seatfit.cli import main

sys.exit(main())
