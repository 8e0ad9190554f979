"""Statistics built on runs: the rules every result is judged by (rules.py), the emulator of a condition's mean
response (mean_emulator.py) and history matching in waves (history_matching.py). Nothing here runs a simulation."""
from calibration.stats.history_matching import MatchResult, Target, history_match
from calibration.stats.mean_emulator import ConditionEmulator, QuadraticEmulator
from calibration.stats.rules import CLEARLY_BETTER_CHI2, IMPLAUSIBILITY_CUTOFF, SampleSummary, summarize

__all__ = ["MatchResult", "Target", "history_match", "ConditionEmulator", "QuadraticEmulator",
           "CLEARLY_BETTER_CHI2", "IMPLAUSIBILITY_CUTOFF", "SampleSummary", "summarize"]
