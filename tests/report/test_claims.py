"""The verdict rule (equipose.report.claims) against scipy's Welch test: an ordering holds when its
95 % Welch interval over seeds excludes zero in the claim's direction, an equality is never
"holds", fewer than 2 seeds is "insufficient"."""

import math
import statistics

import pytest
from scipy import stats as scipy_stats

from equipose.report.claims import Stat, best, better, evaluate, level, paper_gap, welch_half_width, worst
from equipose.report.errors import ReportError


def _stat(values):
    return Stat(statistics.mean(values), statistics.stdev(values), len(values))


def _welch_p(a: Stat, b: Stat) -> float:
    return scipy_stats.ttest_ind_from_stats(a.mean, a.std, a.n, b.mean, b.std, b.n, equal_var=False).pvalue


def test_an_ordering_s_interval_is_scipys_welch_interval_and_swapping_the_rows_flips_it():
    a, b = [50.0, 52.0, 54.0], [60.0, 61.0, 65.0]  # means 52 and 62
    claim = better("ours", "i2s", "asymmetric/median_deg")  # lower is better: the gap is b − a
    out = evaluate(claim, {"ours": _stat(a), "i2s": _stat(b)})
    low, high = scipy_stats.ttest_ind(b, a, equal_var=False).confidence_interval(0.95)
    assert out.gap == pytest.approx(10.0)
    assert (out.gap - out.half_width, out.gap + out.half_width) == (pytest.approx(low), pytest.approx(high))
    assert out.verdict == "holds" and low > 0
    swapped = evaluate(claim, {"ours": _stat(b), "i2s": _stat(a)})
    assert swapped.verdict == "does not hold" and swapped.gap == pytest.approx(-10.0)


@pytest.mark.parametrize("seed", range(20))
def test_the_verdict_of_an_ordering_is_the_two_sided_welch_test_at_5_percent(seed):
    import random

    rng = random.Random(seed)
    a = Stat(rng.uniform(0.3, 0.6), rng.uniform(0.005, 0.08), rng.choice([2, 3, 5]))
    b = Stat(rng.uniform(0.3, 0.6), rng.uniform(0.005, 0.08), rng.choice([2, 3, 5]))
    out = evaluate(better("a", "b", "acc15"), {"a": a, "b": b})  # higher is better: gap a − b
    p = _welch_p(a, b)
    expected = "inconclusive" if p >= 0.05 else "holds" if a.mean > b.mean else "does not hold"
    assert out.verdict == expected


def test_an_equality_inside_its_interval_is_inconclusive_never_holds():
    claim = level("mse", "huber", "asymmetric/median_deg")
    near = evaluate(claim, {"mse": Stat(57.8, 2.0, 3), "huber": Stat(59.3, 0.8, 3)})  # 1.5° apart, interval ± 5.4°
    assert near.verdict == "inconclusive" and near.gap == pytest.approx(-1.5)
    assert near.half_width == pytest.approx(welch_half_width((4.0 / 3, 2), (0.64 / 3, 2)))
    identical = evaluate(claim, {"mse": Stat(50.0, 1.0, 3), "huber": Stat(50.0, 1.0, 3)})
    assert identical.verdict == "inconclusive"
    far = evaluate(claim, {"mse": Stat(57.8, 2.0, 3), "huber": Stat(68.0, 1.6, 3)})
    assert far.verdict == "does not hold" and _welch_p(Stat(57.8, 2.0, 3), Stat(68.0, 1.6, 3)) < 0.05


def test_welch_half_width_by_hand():
    # equal variances and seeds: ν = 2(n − 1); t(0.975, 4) = 2.7764
    assert welch_half_width((1.0 / 3, 2), (1.0 / 3, 2)) == pytest.approx(2.7764451 * math.sqrt(2 / 3), rel=1e-6)
    assert welch_half_width((0.0, 2), (0.0, 2)) == 0.0
    # one variance zero: ν is the other row's
    assert welch_half_width((0.0, 2), (0.25, 4)) == pytest.approx(scipy_stats.t.ppf(0.975, 4) * 0.5)


def test_fewer_than_two_seeds_is_insufficient_unless_a_yardstick_stands_in():
    claim = better("refine", "flat", "asymmetric/median_deg")
    stats = {"refine": Stat(53.48, 0.0, 1), "flat": Stat(52.95, 0.0, 1)}
    out = evaluate(claim, stats)
    assert out.verdict == "insufficient" and out.why == "refine has 1 seed"
    yardstick = Stat(30.0, 5.98, 3)  # the recipe's spread over 3 seeds stands in for one reading's
    with_yardstick = evaluate(claim, stats, yardstick=yardstick)
    # each reading one draw of variance 5.98², ν = (2v)² / (2 v² / 2) = 4
    assert with_yardstick.verdict == "inconclusive"
    assert with_yardstick.half_width == pytest.approx(scipy_stats.t.ppf(0.975, 4) * math.sqrt(2) * 5.98)
    assert evaluate(better("1", "0", "asymmetric/median_deg"), {"1": Stat(48.6, 0, 1), "0": Stat(78.4, 0, 1)},
                    yardstick=yardstick).verdict == "holds"  # 29.8° > 23.5°
    assert evaluate(claim, stats, yardstick=Stat(30.0, 5.98, 1)).verdict == "insufficient"  # a yardstick of one seed


def test_a_nan_mean_is_insufficient():
    out = evaluate(better("a", "b", "median_deg"), {"a": Stat(math.nan, math.nan, 3), "b": Stat(50.0, 1.0, 3)})
    assert out.verdict == "insufficient" and "a has no value" in out.why


def test_best_of_holds_only_against_every_row_and_reports_the_lowest_end_of_its_intervals():
    stats = {"wigner": Stat(57.5, 6.0, 5), "rotmat": Stat(60.7, 3.1, 5), "euler": Stat(108.0, 6.2, 3)}
    out = evaluate(best("wigner", "asymmetric/median_deg"), stats)
    assert out.verdict == "inconclusive" and out.against == "rotmat" and out.gap == pytest.approx(3.2)
    low = {b: g - h for b, (g, h, _) in out.pairs.items()}
    assert out.against == min(low, key=low.get)
    assert evaluate(best("wigner", "asymmetric/median_deg", among=("euler",)), stats).verdict == "holds"
    assert evaluate(best("euler", "asymmetric/median_deg"), stats).verdict == "does not hold"
    assert evaluate(worst("euler", "asymmetric/median_deg"), stats).verdict == "holds"  # 47.3° above rotmat, p < 0.05
    assert _welch_p(stats["euler"], stats["rotmat"]) < 0.05


def test_a_claim_naming_a_missing_row_is_an_error_naming_it():
    with pytest.raises(ReportError, match=r"names the row 'laplace', which is not a row of ours \(rows: ours, i2s\)"):
        evaluate(better("ours", "laplace", "median_deg"), {"ours": Stat(1, 1, 3), "i2s": Stat(2, 1, 3)})


def test_the_papers_gap_is_the_same_difference_on_the_papers_rows():
    claim = better("ours", "fisher", "median_deg", paper=("ours (ResNet-101)", "fisher (ResNet-101)"))
    gap, against = paper_gap(claim, {"ours (ResNet-101)": 11.9, "fisher (ResNet-101)": 17.1})
    assert gap == pytest.approx(5.2) and against == "fisher (ResNet-101)"
    assert math.isnan(paper_gap(better("a", "b", "acc15", paper=None), {})[0])
