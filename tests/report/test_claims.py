"""The verdict rule (equipose.report.claims) against verdicts worked out by hand from its
statement: an ordering holds when its gap exceeds both rows' std, an equality is never "holds",
fewer than 2 seeds is "insufficient"."""

import math
import statistics

import pytest

from equipose.report.claims import Stat, best, better, evaluate, level, paper_gap, worst
from equipose.report.errors import ReportError


def _stat(values):
    return Stat(statistics.mean(values), statistics.stdev(values), len(values))


def test_an_ordering_holds_beyond_both_spreads_and_swapping_the_rows_numbers_flips_it():
    a, b = [50.0, 52.0, 54.0], [60.0, 61.0, 65.0]  # means 52 and 62, stds 2 and 2.65
    claim = better("ours", "i2s", "asymmetric/median_deg")  # lower is better
    out = evaluate(claim, {"ours": _stat(a), "i2s": _stat(b)})
    assert out.verdict == "holds"
    assert out.gap == pytest.approx(10.0) and out.noise == pytest.approx(statistics.stdev(b))
    swapped = evaluate(claim, {"ours": _stat(b), "i2s": _stat(a)})
    assert swapped.verdict == "does not hold" and swapped.gap == pytest.approx(-10.0)


def test_higher_is_better_for_accuracies_and_the_threshold_is_strict():
    claim = better("a", "b", "acc15")
    # gap 0.1, noise exactly 0.1: not beyond it
    assert evaluate(claim, {"a": Stat(0.5, 0.1, 3), "b": Stat(0.4, 0.05, 3)}).verdict == "inconclusive"
    assert evaluate(claim, {"a": Stat(0.5, 0.099, 3), "b": Stat(0.4, 0.05, 3)}).verdict == "holds"
    assert evaluate(claim, {"a": Stat(0.4, 0.05, 3), "b": Stat(0.5, 0.099, 3)}).verdict == "does not hold"


def test_an_equality_within_noise_is_inconclusive_never_holds():
    claim = level("mse", "huber", "asymmetric/median_deg")
    near = evaluate(claim, {"mse": Stat(57.8, 2.0, 3), "huber": Stat(59.3, 0.8, 3)})  # 1.5° apart, noise 2.0°
    assert near.verdict == "inconclusive" and near.gap == pytest.approx(-1.5)
    identical = evaluate(claim, {"mse": Stat(50.0, 1.0, 3), "huber": Stat(50.0, 1.0, 3)})
    assert identical.verdict == "inconclusive"
    far = evaluate(claim, {"mse": Stat(57.8, 2.0, 3), "huber": Stat(68.0, 1.6, 3)})
    assert far.verdict == "does not hold"


def test_fewer_than_two_seeds_is_insufficient_unless_a_yardstick_stands_in():
    claim = better("refine", "flat", "asymmetric/median_deg")
    stats = {"refine": Stat(53.48, 0.0, 1), "flat": Stat(52.95, 0.0, 1)}
    out = evaluate(claim, stats)
    assert out.verdict == "insufficient" and out.why == "refine has 1 seed"
    with_yardstick = evaluate(claim, stats, yardstick=5.98)
    assert with_yardstick.verdict == "inconclusive" and with_yardstick.noise == 5.98
    assert evaluate(better("1", "0", "asymmetric/median_deg"), {"1": Stat(58.6, 0, 1), "0": Stat(68.4, 0, 1)},
                    yardstick=5.98).verdict == "holds"  # 9.8° > 5.98°


def test_a_nan_mean_is_insufficient():
    out = evaluate(better("a", "b", "median_deg"), {"a": Stat(math.nan, math.nan, 3), "b": Stat(50.0, 1.0, 3)})
    assert out.verdict == "insufficient" and "a has no value" in out.why


def test_best_of_holds_only_against_every_row_and_names_the_closest():
    stats = {"wigner": Stat(57.5, 6.0, 5), "rotmat": Stat(60.7, 3.1, 5), "euler": Stat(108.0, 6.2, 3)}
    out = evaluate(best("wigner", "asymmetric/median_deg"), stats)
    assert out.verdict == "inconclusive" and out.against == "rotmat" and out.gap == pytest.approx(3.2)
    assert evaluate(best("wigner", "asymmetric/median_deg", among=("euler",)), stats).verdict == "holds"
    assert evaluate(best("euler", "asymmetric/median_deg"), stats).verdict == "does not hold"
    assert evaluate(worst("euler", "asymmetric/median_deg"), stats).verdict == "holds"  # 47.3° above rotmat, noise 6.2°


def test_a_claim_naming_a_missing_row_is_an_error_naming_it():
    with pytest.raises(ReportError, match=r"names the row 'laplace', which is not a row of ours \(rows: ours, i2s\)"):
        evaluate(better("ours", "laplace", "median_deg"), {"ours": Stat(1, 1, 3), "i2s": Stat(2, 1, 3)})


def test_the_papers_gap_is_the_same_difference_on_the_papers_rows():
    claim = better("ours", "fisher", "median_deg", paper=("ours (ResNet-101)", "fisher (ResNet-101)"))
    gap, against = paper_gap(claim, {"ours (ResNet-101)": 11.9, "fisher (ResNet-101)": 17.1})
    assert gap == pytest.approx(5.2) and against == "fisher (ResNet-101)"
    assert math.isnan(paper_gap(better("a", "b", "acc15", paper=None), {})[0])
