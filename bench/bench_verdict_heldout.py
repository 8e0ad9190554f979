"""Should held-out prediction enter diagnose's verdict? (issue 45 item 5)

Reads the trial rows that bench/bench_diagnose_bean.py prints (one JSON line a trial, with every candidate's
leave-one-condition-out errors and their noise sd) and re-judges its verdict by three rules beside the one
diagnose has (``current``, ranking.verdict_of: a chi-square improvement over the candidate's own null lower by
CLEARLY_BETTER_CHI2 than the rival's names an effect alone):

- ``heldout``: of the two candidates the verdict is between, the one whose held-out chi-square (the sum over the
  left-out conditions of (relative error / its noise sd)^2) is lower by at least CLEARLY_BETTER_CHI2 is named;
- ``recommended``: after a follow-up, the same on the recommended condition alone (its own residual when it is
  left out and predicted from the rest);
- ``raw``: an `effect` verdict stands only if the named effect is clearly better on the plain chi-square as well
  (it can only turn `effect` into `ambiguous`).

A rule would enter the verdict only if it names the truth more often on the labs where the law is hidden and
makes no confident wrong answer where the offset is (the issue's condition). The labs' own rows are the data: no
run is made here.

Usage: python -m bench.bench_verdict_heldout ROWS.jsonl [ROWS.jsonl ...]
(the cases of TRUTH; the truth is the case's hidden effect). One JSON summary line a case and rule.
"""
from __future__ import annotations

import argparse
import json

from calibration.diagnosis.ranking import p_threshold
from calibration.stats.rules import CLEARLY_BETTER_CHI2

TRUTH = {"vdr": "velocity_dependent_restitution", "offset": "rebound_reading_offset", "bed_vdr":
         "velocity_dependent_restitution", "bed_offset": "rebound_reading_offset",
         "bed_set_cohesion_top": "cohesion_between_beans", "bed_set_cohesion": "cohesion_between_beans"}


def heldout_chi2(entry: dict, only: str | None = None) -> float:
    """A ranking entry's held-out chi-square over its left-out conditions (or the one labelled ``only``)."""
    return sum((e / sd) ** 2 for cond, e, sd in entry["heldout"] if sd > 0 and (only is None or cond == only))


def rival(outcome: dict) -> dict | None:
    """The named effect's rival as ranking.verdict_of picks it: the next candidate in the ranking whose likelihood
    ratio is significant (ranking.p_threshold over the candidates ranked)."""
    rows = outcome["ranking"]
    names = [r["effect"] for r in rows]
    after = rows[names.index(outcome["best"]) + 1:]
    return next((r for r in after if r["p_value"] < p_threshold(len(rows))), None)


def rejudged(outcome: dict, rule: str, recommended: str | None = None) -> tuple[str, str | None]:
    """(verdict, named effect) of one diagnosis under ``rule`` (current, heldout, recommended, raw)."""
    verdict, best = outcome["verdict"], outcome["best"]
    if rule == "raw":
        # Named alone only if clearly better on the plain chi-square too, not only on the improvement over its own
        # null (chi2_nested): a candidate whose emulators fit its own null badly gains there what it did not earn
        # on the data. It can only turn `effect` into `ambiguous`.
        if verdict == "effect":
            other = rival(outcome)
            mine = next(r for r in outcome["ranking"] if r["effect"] == best)
            if other is not None and other["chi2"] - mine["chi2"] < CLEARLY_BETTER_CHI2:
                return "ambiguous", None
        return verdict, best
    if rule == "current" or verdict != "ambiguous":
        return verdict, best
    if rule == "recommended" and recommended is None:
        return verdict, best   # no follow-up measured: nothing of its own to predict
    a, b = outcome["ambiguous_between"][:2]
    rows = {r["effect"]: r for r in outcome["ranking"]}
    only = recommended if rule == "recommended" else None
    ha, hb = heldout_chi2(rows[a], only), heldout_chi2(rows[b], only)
    if abs(ha - hb) >= CLEARLY_BETTER_CHI2:
        return "effect", a if ha < hb else b
    return verdict, best


def summary(case: str, rows: list[dict], rule: str) -> dict:
    truth = TRUTH[case]
    first = [rejudged(r, rule) for r in rows]
    after = [rejudged(r["follow_up"], rule, r["follow_up"]["conditions"][0]) if "follow_up" in r else first[i]
             for i, r in enumerate(rows)]

    def tally(judged):
        return {"named_right": sum(v == "effect" and b == truth for v, b in judged),
                "confident_wrong": sum(v == "effect" and b != truth for v, b in judged),
                "ambiguous": sum(v == "ambiguous" for v, _ in judged),
                "none_or_unexplained": sum(v in ("none", "unexplained") for v, _ in judged)}
    return {"case": case, "rule": rule, "labs": len(rows), "first_round": tally(first), "after_follow_up": tally(after),
            "labs_moved": [r["seed"] for r, x, y in zip(rows, after, [rejudged(r.get("follow_up", r), "current")
                                                                     for r in rows]) if x != y]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rows", nargs="+", help="JSONL files of bench_diagnose_bean trial rows")
    args = ap.parse_args(argv)
    by_case: dict = {}
    for path in args.rows:
        with open(path) as f:
            for line in f:
                row = json.loads(line)
                if "seed" in row and row.get("case") in TRUTH:
                    by_case.setdefault(row["case"], []).append(row)
    out = []
    for case, rows in sorted(by_case.items()):
        for rule in ("current", "heldout", "recommended", "raw"):
            out.append(summary(case, rows, rule))
            print(json.dumps(out[-1]), flush=True)
    return out


if __name__ == "__main__":
    main()
