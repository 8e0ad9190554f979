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

# Limits that follow from the seed layout (calibration/data/seeds.py): each stream's block holds this many runs.
MAX_SEED_STREAM = 199         # bean-steel seed streams (--seed-stream): 10^7 seeds each
# A verification's runs are added until the 95 % CI of its mean is no wider than its target (the paper's own
# verification error, for a bean-steel step), at most this many in all: a drop of the 12-sphere bean scatters
# 20-35 %, so a 3.5 % half-width takes ~200 drops (~1 min on 2 cores); the cap keeps a scattering stand-in finite.
MAX_VERIFICATION_RUNS = 400   # runs of one verification (a bean-steel step's, a bean-bean optimum's, the waves')
MAX_CHECK_HEAPS = 50          # heaps of reproduce's bean-bean check
MAX_WAVES = 4                 # waves of a history match (1000 seeds a wave)
MAX_POINTS_PER_WAVE = 100     # design points of one wave (point < 100)
MAX_RUNS_PER_POINT = 40       # runs of a waves target at one design point (seeds 100 apart per replicate; the first
                              # 10 in the waves' block, the rest in its extension: seeds.wave_seed)
MAX_LAB_SEED = 9999           # a virtual lab's seed
MAX_LAB_RUNS = 1000           # runs of one virtual lab (conditions x replicates)
