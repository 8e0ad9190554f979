"""The paper check recomputes the paper's derived numbers; the ones it flags must be exactly the errata that
docs/paper-notes.md lists (found there by hand), and the ones it passes must be those the paper got right."""
from calibration.paper.checks import format_checks, paper_checks


def test_flags_are_the_known_errata():
    checks = {c["what"]: c for c in paper_checks()}
    flagged = {w for w, c in checks.items() if not c["agrees"]}
    expected_flags = {
        "seed mass from density",                                   # erratum 8
        "restitution from the drop test, eq. (7)",                  # erratum 1
        "static friction from the slide angle",                     # erratum 3
        "bean-steel static friction: root of eq. (9) at the bench value 24.15",  # erratum 2
        "eq. (13) refitted from Table 4",                           # erratum 6 (BC)
        "eq. (13)'s minimum inside eq. (14)'s bounds",              # erratum 7
        "Table 3: natural value of the axial code 1.682",           # the axial points at +-2 steps
    }
    assert flagged == expected_flags
    assert checks["eq. (13) refitted from Table 4"]["note"] == "BC: Table 4 gives 455.99, eq. (13) prints 459.99"
    assert abs(checks["restitution from the drop test, eq. (7)"]["recomputed"] - 0.4441) < 1e-4
    assert abs(checks["bean-steel static friction: root of eq. (9) at the bench value 24.15"]["recomputed"] - 0.931) < 1e-3
    # docs/paper-notes.md erratum 7: with eq. (13) as printed the minimum is ~1.97 % and the reported optimum gives ~2.44 %.
    note = checks["eq. (13)'s minimum inside eq. (14)'s bounds"]["note"]
    assert "minimum 1.97 %" in note and "2.44 % at the reported optimum" in note
    assert "FLAG" in format_checks(list(checks.values()))
