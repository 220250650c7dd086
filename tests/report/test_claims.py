"""The verdict rule (equipose.report.claims) against scipy: an ordering's interval and p are
Welch's (paired: the paired t), an equality is two one-sided tests against its margin and can
hold, "best of" is an intersection-union test shown with the pair that decides it, Holm's
step-down decides a family, an exact permutation test stands beside the t, fewer than 2 seeds is
"insufficient"."""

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


def test_an_equality_is_two_one_sided_tests_against_its_margin_and_can_hold():
    claim = level("mse", "huber", "asymmetric/median_deg", margin=2.0)
    a, b = [57.0, 57.4, 57.8, 58.1, 57.5], [57.2, 57.9, 57.6, 57.4, 58.0]
    near = evaluate(claim, {"mse": _stat(a), "huber": _stat(b)})
    # Schuirmann by hand: both one-sided Welch tests of the shifted difference, the larger p
    lower = scipy_stats.ttest_ind([x + 2.0 for x in a], b, equal_var=False, alternative="greater").pvalue
    upper = scipy_stats.ttest_ind([x - 2.0 for x in a], b, equal_var=False, alternative="less").pvalue
    assert near.p == pytest.approx(max(lower, upper), rel=1e-6)
    assert near.verdict == "holds" and near.test == "tost, welch" and near.margin == 2.0
    assert near.gap == pytest.approx(statistics.mean(a) - statistics.mean(b))  # a − b, not the claim's direction
    wide = evaluate(claim, {"mse": Stat(57.8, 2.0, 3), "huber": Stat(59.3, 0.8, 3)})  # 1.5° apart, interval ± 5.4°
    assert wide.verdict == "inconclusive" and wide.gap == pytest.approx(-1.5)
    assert wide.half_width == pytest.approx(welch_half_width((4.0 / 3, 2), (0.64 / 3, 2)))
    far = evaluate(claim, {"mse": Stat(57.8, 0.5, 5), "huber": Stat(68.0, 0.6, 5)})  # beyond the margin
    assert far.verdict == "does not hold" and far.direction == "does not hold"
    p_apart = scipy_stats.ttest_ind_from_stats(57.8 + 2.0, 0.5, 5, 68.0, 0.6, 5, equal_var=False, alternative="less").pvalue
    assert far.p == pytest.approx(p_apart, rel=1e-6)
    assert level("a", "b", "acc15").equivalence_margin == 0.05 and level("a", "b", "median_deg").equivalence_margin == 2.0


def test_a_paired_claim_is_the_paired_t_over_the_seeds_both_rows_have():
    a = {"0": 10.0, "1": 14.0, "2": 9.0, "3": 12.0}
    b = {"0": 10.6, "1": 14.5, "2": 9.8, "3": 12.4, "4": 30.0}  # seed 4 only in b: left out of the pairs
    stats = {"healpix": _stat(list(a.values())), "random": _stat(list(b.values()))}
    claim = better("healpix", "random", "asymmetric/median_deg")
    out = evaluate(claim, stats, samples={"healpix": a, "random": b}, paired=True)
    ref = scipy_stats.ttest_rel([b[k] for k in a], list(a.values()))
    low, high = ref.confidence_interval(0.95)
    assert out.test == "paired t" and out.paired and out.seeds == ("0", "1", "2", "3")
    assert out.p == pytest.approx(ref.pvalue) and (out.low, out.high) == (pytest.approx(low), pytest.approx(high))
    assert out.verdict == "holds"  # every seed 0.4–0.8° apart: paired, decided
    unpaired = evaluate(claim, stats, samples={"healpix": a, "random": b})
    assert unpaired.test == "welch" and unpaired.verdict == "inconclusive"  # the seeds' spread swamps it


def test_the_exact_permutation_p_is_scipys_and_a_3_against_3_verdict_rests_on_normality():
    a, b = [50.0, 52.0, 54.0], [60.0, 61.0, 65.0]
    out = evaluate(better("ours", "i2s", "asymmetric/median_deg"), {"ours": _stat(a), "i2s": _stat(b)},
                   samples={"ours": dict(enumerate(a)), "i2s": dict(enumerate(b))})
    ref = scipy_stats.permutation_test((a, b), lambda x, y: sum(x) / len(x) - sum(y) / len(y), n_resamples=math.inf,
                                       permutation_type="independent", alternative="two-sided")
    assert out.exact_p == pytest.approx(ref.pvalue) == pytest.approx(0.1)  # the floor at 3 against 3: 2 / C(6, 3)
    assert out.verdict == "holds" and out.normality_only
    five = [50.0, 51.0, 52.0, 53.0, 54.0], [60.0, 61.0, 62.0, 63.0, 65.0]
    out5 = evaluate(better("ours", "i2s", "asymmetric/median_deg"), {"ours": _stat(five[0]), "i2s": _stat(five[1])},
                    samples={"ours": dict(enumerate(five[0])), "i2s": dict(enumerate(five[1]))})
    assert out5.exact_p == pytest.approx(2 / math.comb(10, 5)) and out5.verdict == "holds" and not out5.normality_only


def test_holm_step_down_by_hand_and_a_family_decided_together():
    from equipose.report.claims import decide_family
    from equipose.report.inference import holm

    # m = 4: sorted 0.01, 0.02, 0.03, 0.2 → 0.04, max(0.04, 0.06), max(.06, .06), max(.06, .2)
    assert holm([0.03, 0.01, 0.2, 0.02, math.nan]) == pytest.approx([0.06, 0.04, 0.2, 0.06, math.nan], nan_ok=True)
    claim = better("a", "b", "acc15")
    outs = [evaluate(claim, {"a": Stat(0.6 + d, 0.01, 5), "b": Stat(0.6, 0.01, 5)}) for d in (0.02, 0.016, 0.0)]
    p = [o.p for o in outs]
    assert outs[1].verdict == "holds" and p[1] < 0.05  # alone it holds
    decide_family(outs)
    assert [o.p_adjusted for o in outs] == pytest.approx(holm(p))
    assert [o.verdict for o in outs] == ["holds", "inconclusive", "inconclusive"]  # in the family of three it does not


def test_seeds_added_after_looking_split_alpha_over_the_looks():
    from equipose.report.claims import table_alpha

    assert table_alpha([3, 3, 3]) == (0.05, 1)
    assert table_alpha([5, 3, 5]) == (0.025, 2)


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


def test_best_of_is_an_intersection_union_test_shown_with_the_pair_that_decides_it():
    stats = {"wigner": Stat(57.5, 6.0, 5), "rotmat": Stat(60.7, 3.1, 5), "euler": Stat(108.0, 6.2, 3)}
    out = evaluate(best("wigner", "asymmetric/median_deg"), stats)
    # holds against euler, not decided against rotmat: the weakest pair (the largest p) decides
    assert out.verdict == "inconclusive" and out.against == "rotmat" and out.gap == pytest.approx(3.2)
    assert out.p == pytest.approx(_welch_p(stats["wigner"], stats["rotmat"])) == max(p for _, _, p in out.pairs.values())
    assert evaluate(best("wigner", "asymmetric/median_deg", among=("euler",)), stats).verdict == "holds"
    refuted = evaluate(best("rotmat", "asymmetric/median_deg"), {**stats, "quat": Stat(80.0, 1.0, 5)})
    # rows ahead of rotmat: wigner only (not significant), so the refutation is inconclusive
    assert refuted.against == "wigner" and refuted.direction == "does not hold" and refuted.verdict == "inconclusive"
    assert refuted.p == pytest.approx(min(1.0, 3 * _welch_p(stats["rotmat"], stats["wigner"])))  # Bonferroni over 3 pairs
    beaten = evaluate(best("euler", "asymmetric/median_deg"), stats)
    strongest = min(("wigner", "rotmat"), key=lambda r: _welch_p(stats["euler"], stats[r]))
    assert beaten.verdict == "does not hold" and beaten.against == strongest  # the strongest refutation shown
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
