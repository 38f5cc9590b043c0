"""``analysis.convergence.meets``: a target reached up to round-off, and nothing looser."""

import math

from scipy.stats import spearmanr

from analysis.convergence import RANK_MIN, meets


def test_one_swap_of_five_designs_is_exactly_the_rank_target():
    rho = spearmanr([1, 2, 3, 4, 5], [1, 2, 3, 5, 4]).statistic  # 1 - 6*2/120 = 0.9 exactly
    assert meets(rho, RANK_MIN)


def test_anything_below_the_target_by_more_than_round_off_misses():
    assert not meets(0.9 - 1e-9, 0.9)
    assert not meets(spearmanr([1, 2, 3, 4, 5], [1, 2, 4, 5, 3]).statistic, RANK_MIN)  # 0.7
    assert not meets(math.nan, 0.9)
    assert meets(0.85, 0.85) and meets(1.0, 0.85)
