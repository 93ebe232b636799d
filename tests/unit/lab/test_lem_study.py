"""The LEM study's typical steps: the median over seeds, a run that never reached the rate
counted at the budget (so a method that fails is not flattered)."""

from roboinfant.lab.lem_study import Row


def test_a_run_that_never_got_there_counts_at_the_budget():
    assert Row.typical([100, 300, 200], 1000) == 200
    assert Row.typical([100, None, None], 1000) == 1000
    assert Row.typical([None], 500) == 500
