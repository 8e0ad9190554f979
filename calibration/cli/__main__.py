"""`python -m calibration.cli` is `beancal`."""
import sys

from calibration.cli import main

sys.exit(main())
