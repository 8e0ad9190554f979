"""bench/bench_verdict_heldout.py's re-judging of ambiguous verdicts by held-out prediction (issue 45 item 5), on
hand-made trial rows whose answer is worked out by hand: the rule is arithmetic on recorded errors, no run."""
from bench.bench_verdict_heldout import heldout_chi2, rejudged, summary
from calibration.stats.rules import CLEARLY_BETTER_CHI2


def _row(verdict, best, law_errors, offset_errors, seed=1):
    """A trial row ambiguous between the law and the offset; each left-out condition's error with noise sd 0.05."""
    def entry(effect, errors):
        return {"effect": effect, "heldout": [[f"drop {h} mm", e, 0.05] for h, e in zip((100, 400, 700), errors)]}
    return {"case": "vdr", "seed": seed, "verdict": verdict, "best": best,
            "ambiguous_between": ["velocity_dependent_restitution", "rebound_reading_offset"],
            "ranking": [entry("velocity_dependent_restitution", law_errors),
                        entry("rebound_reading_offset", offset_errors)]}


def test_heldout_chi2_sums_squared_standardised_errors():
    row = _row("ambiguous", "velocity_dependent_restitution", (0.05, -0.10, 0.0), (0.2, 0.0, 0.0))
    law = row["ranking"][0]
    assert abs(heldout_chi2(law) - (1.0 + 4.0)) < 1e-12       # (0.05/0.05)^2 + (0.10/0.05)^2
    assert abs(heldout_chi2(law, only="drop 400 mm") - 4.0) < 1e-12


def test_heldout_rule_names_the_clearly_better_predictor_and_leaves_a_close_call():
    clear = _row("ambiguous", "rebound_reading_offset", (0.0, 0.0, 0.0), (0.2, 0.2, 0.0))    # offset chi2 32
    assert 32 >= CLEARLY_BETTER_CHI2
    assert rejudged(clear, "heldout") == ("effect", "velocity_dependent_restitution")
    assert rejudged(clear, "current") == ("ambiguous", "rebound_reading_offset")
    close = _row("ambiguous", "rebound_reading_offset", (0.05, 0.0, 0.0), (0.0, 0.05, 0.0))  # both chi2 1
    assert rejudged(close, "heldout") == ("ambiguous", "rebound_reading_offset")
    # a verdict that was not ambiguous is never re-judged
    named = {**clear, "verdict": "effect"}
    assert rejudged(named, "heldout") == ("effect", "rebound_reading_offset")


def test_recommended_rule_needs_a_follow_up_and_reads_only_its_condition():
    row = _row("ambiguous", "rebound_reading_offset", (0.0, 0.0, 0.0), (0.3, 0.0, 0.0))
    assert rejudged(row, "recommended") == ("ambiguous", "rebound_reading_offset")     # nothing measured after
    assert rejudged(row, "recommended", "drop 400 mm") == ("ambiguous", "rebound_reading_offset")  # equal there
    assert rejudged(row, "recommended", "drop 100 mm") == ("effect", "velocity_dependent_restitution")


def test_summary_tallies_first_round_and_after_follow_up():
    ambiguous = _row("ambiguous", "rebound_reading_offset", (0.0, 0.0, 0.0), (0.3, 0.3, 0.3), seed=1)
    wrong = {**_row("effect", "rebound_reading_offset", (0.0,) * 3, (0.0,) * 3, seed=2)}
    ambiguous["follow_up"] = {**_row("ambiguous", "rebound_reading_offset", (0.0,) * 3, (0.3, 0.0, 0.0)),
                              "conditions": ["drop 100 mm"]}
    cur = summary("vdr", [ambiguous, wrong], "current")
    assert cur["first_round"] == {"named_right": 0, "confident_wrong": 1, "ambiguous": 1, "none_or_unexplained": 0}
    held = summary("vdr", [ambiguous, wrong], "heldout")
    assert held["first_round"]["named_right"] == 1 and held["first_round"]["confident_wrong"] == 1
    rec = summary("vdr", [ambiguous, wrong], "recommended")
    assert rec["first_round"]["ambiguous"] == 1                       # no follow-up condition in the first round
    assert rec["after_follow_up"]["named_right"] == 1 and rec["labs_moved"] == [1]


def test_raw_rule_asks_the_plain_chi_square_too():
    """A law named on its improvement over its own null (chi2_nested 4.6 better) but no better than the offset on
    the plain chi-square (0.5 against 0.2) is ambiguous under the raw rule; a clear plain gap keeps it named."""
    def entry(effect, chi2, nested, p=1e-6):
        return {"effect": effect, "chi2": chi2, "chi2_nested": nested, "p_value": p, "heldout": []}
    named = {"case": "bed_offset", "seed": 1, "verdict": "effect", "best": "velocity_dependent_restitution",
             "ambiguous_between": [], "ranking": [entry("velocity_dependent_restitution", 0.5, -4.4),
                                                  entry("rebound_reading_offset", 0.2, 0.2),
                                                  entry("air_drag", 20.0, 35.0, p=0.5)]}
    assert rejudged(named, "current") == ("effect", "velocity_dependent_restitution")
    assert rejudged(named, "raw") == ("ambiguous", None)
    clear = {**named, "ranking": [entry("velocity_dependent_restitution", 0.5, -4.4),
                                  entry("rebound_reading_offset", 6.0, 6.0)]}
    assert rejudged(clear, "raw") == ("effect", "velocity_dependent_restitution")
    lone = {**named, "ranking": [entry("velocity_dependent_restitution", 0.5, -4.4),
                                 entry("rebound_reading_offset", 0.2, 0.2, p=0.5)]}   # no significant rival
    assert rejudged(lone, "raw") == ("effect", "velocity_dependent_restitution")
