"""Every limit on what an input may ask for, defined once: the work a command or a file may order, and the size
of what a reader accepts before it parses (a photo's pixel count is the image reader's: rigs.image). A value beyond a limit is bad input (exit 2, naming it), never a
MemoryError or an hour of runs."""
from __future__ import annotations

MAX_REPEATS = 1000            # seeds a command runs for one setup (--repeats)
MAX_LEVELS = 50               # levels of one single-factor calibration step
MAX_STEP_REPEATS = 100        # repeats a level of a calibration step
MAX_JSON_BYTES = 10_000_000   # a params file
MAX_JSON_DEPTH = 20           # nesting of a params file (a result file nests 4 deep)
MAX_NUMBER_DIGITS = 30        # digits of one number in a params file (a double holds 17)
MAX_CSV_FIELD = 10_000        # characters in one CSV cell
