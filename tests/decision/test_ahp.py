import numpy as np
import pytest

from crplan.decision.ahp import (
    CRITERIA,
    RANDOM_INDEX,
    ahp_weights,
    judgements_for_priorities,
    matrix_from_judgements,
    parse_matrix,
    preset_weights,
    prioritised_criteria,
    table3_presets,
)
from crplan.errors import AHPError, InconsistentJudgements

PAPER = "1,3,5;1/3,1,9;1/5,1/9,1"


def test_paper_example_weights_and_cr():
    r = ahp_weights(parse_matrix(PAPER), ("a", "b", "c"), allow_inconsistent=True)
    assert np.round(r.weights, 3).tolist() == [0.589, 0.344, 0.067]
    assert r.cr == pytest.approx(0.28, abs=0.005)
    assert not r.consistent


def test_paper_example_is_an_error_by_default():
    # 3 x 3: every judgement departs equally (a tie in exact arithmetic), so all are named
    with pytest.raises(InconsistentJudgements, match=r"0\.280.*cannot be located") as e:
        ahp_weights(parse_matrix(PAPER), ("a", "b", "c"))
    assert all(f"{j}" in str(e.value) for j in ("a:b=3", "a:c=5", "b:c=9"))


@pytest.mark.parametrize("perturb", [0.0, 1e-15, -1e-15, 1e-13])
def test_three_by_three_tie_does_not_depend_on_rounding(perturb):
    a = parse_matrix(PAPER)
    a[0, 1] *= 1 + perturb
    a[1, 0] = 1 / a[0, 1]
    with pytest.raises(InconsistentJudgements) as e:
        ahp_weights(a, ("a", "b", "c"))
    assert "3 judgements are equally inconsistent" in str(e.value)


def test_four_by_four_unique_culprit_is_named():
    # consistent weights 8:4:2:1, then one judgement broken: c:d should be 2, is 1/9
    names = ("a", "b", "c", "d")
    w = np.array([8.0, 4.0, 2.0, 1.0])
    a = w[:, None] / w[None, :]
    a[2, 3], a[3, 2] = 1 / 9, 9.0
    with pytest.raises(InconsistentJudgements) as e:
        ahp_weights(a, names)
    msg = str(e.value)
    assert "the most inconsistent judgement is d:c=9" in msg
    assert "equally" not in msg


def test_consistent_matrix_has_zero_cr():
    r = ahp_weights(parse_matrix("1,2,4;1/2,1,2;1/4,1/2,1"), ("a", "b", "c"))
    assert r.cr == pytest.approx(0, abs=1e-9)
    assert r.weights == pytest.approx([4 / 7, 2 / 7, 1 / 7])


def test_geometric_mean_option():
    r = ahp_weights(parse_matrix("1,2,4;1/2,1,2;1/4,1/2,1"), ("a", "b", "c"),
                    method="geometric_mean")
    assert r.weights == pytest.approx([4 / 7, 2 / 7, 1 / 7])


def test_random_index_table():
    """Saaty's RI(n) is the mean CI of random reciprocal matrices whose judgements are
    drawn uniformly from the 17 values 1/9..1/2, 1, 2..9: recompute it by simulation.
    Saaty's early simulations used few matrices; at n = 3 his 0.58 is known to sit above
    the large-sample mean (about 0.52), elsewhere within 0.03 of it."""
    scale = np.array([1 / v for v in range(9, 1, -1)] + list(range(1, 10)), dtype=float)
    rng = np.random.default_rng(1980)
    assert len(RANDOM_INDEX) == 10
    for n in range(1, 11):
        upper = np.triu_indices(n, 1)
        a = np.ones((10_000, n, n))
        v = rng.choice(scale, (10_000, len(upper[0])))
        a[:, upper[0], upper[1]] = v
        a[:, upper[1], upper[0]] = 1 / v
        mean_ci = ((np.linalg.eigvals(a).real.max(axis=1) - n) / max(n - 1, 1)).mean()
        tolerance = 0.07 if n == 3 else 0.035
        assert RANDOM_INDEX[n - 1] == pytest.approx(mean_ci, abs=tolerance), n
    assert RANDOM_INDEX[:2] == (0, 0)  # every 1x1 and 2x2 reciprocal matrix is consistent
    assert all(x < y for x, y in zip(RANDOM_INDEX[2:], RANDOM_INDEX[3:]))


@pytest.mark.parametrize("n", range(3, 11))
@pytest.mark.parametrize("a", [2.0, 9.0])
def test_cr_of_matrices_with_a_known_lambda_max(n, a):
    """A circulant reciprocal matrix with first row (1, a, 1, ..., 1, 1/a) has equal row
    sums n - 2 + a + 1/a, and a positive matrix's Perron root is its common row sum (the
    eigenvector is all ones): so lambda_max, CI and equal weights are known by hand, and
    CR = CI / RI(n) must use RI's entry for this n."""
    first = np.ones(n)
    first[1], first[-1] = a, 1 / a
    m = np.array([np.roll(first, i) for i in range(n)])
    r = ahp_weights(m, [f"c{i}" for i in range(n)], allow_inconsistent=True)
    ci = (a + 1 / a - 2) / (n - 1)
    assert r.lambda_max == pytest.approx(n - 2 + a + 1 / a, rel=1e-9)
    assert r.weights == pytest.approx(np.full(n, 1 / n), rel=1e-9)
    assert r.ci == pytest.approx(ci, rel=1e-9)
    assert r.cr == pytest.approx(ci / RANDOM_INDEX[n - 1], rel=1e-9)


#: Table 3's order of combinations (paper §5.1): each criterion alone, then each pair,
#: then each triple, in the order distance, motor, mechanical, accuracy; 15 is all four.
TABLE3_PRIORITISED = (
    [("distance",), ("motor",), ("mechanical",), ("accuracy",)]
    + [("distance", "motor"), ("distance", "mechanical"), ("distance", "accuracy"),
       ("motor", "mechanical"), ("motor", "accuracy"), ("mechanical", "accuracy")]
    + [("distance", "motor", "mechanical"), ("distance", "motor", "accuracy"),
       ("distance", "mechanical", "accuracy"), ("motor", "mechanical", "accuracy")]
)


def test_table3_presets_match_the_paper_file():
    """Combinations 1-14 are AHP results of judgement 9 for each prioritised criterion
    over each other one (SPEC §4), printed to 3 decimals; 15 is 1, 1, 1, 1 (kept
    unnormalised). Recomputed from the judgements, not read from a copy of the file."""
    assert CRITERIA == ("distance", "motor", "mechanical", "accuracy")
    for combination, prioritised in enumerate(TABLE3_PRIORITISED, start=1):
        judgements = {(p, o): 9.0 for p in prioritised for o in CRITERIA
                      if o not in prioritised}
        m = matrix_from_judgements(judgements, CRITERIA, fill_equal=True)
        w = ahp_weights(m, CRITERIA).weights
        # by hand: the matrix is consistent, k prioritised criteria get 9 / (9k + 4 - k)
        k = len(prioritised)
        by_hand = [(9 if c in prioritised else 1) / (8 * k + 4) for c in CRITERIA]
        assert w == pytest.approx(by_hand, rel=1e-9)
        assert preset_weights(combination).tolist() == np.round(w, 3).tolist(), combination
    assert preset_weights(15).tolist() == [1, 1, 1, 1]
    assert sorted(table3_presets()) == list(range(1, 16))


@pytest.mark.parametrize("combination", range(1, 15))
def test_combinations_1_to_14_follow_from_judgements_of_9(combination):
    prio = prioritised_criteria(combination)
    m = matrix_from_judgements(judgements_for_priorities(prio), CRITERIA, fill_equal=True)
    w = ahp_weights(m, CRITERIA).weights
    assert np.round(w, 3) == pytest.approx(preset_weights(combination), abs=1e-3)


def test_named_judgements():
    m = matrix_from_judgements(["distance:motor=3", "motor:accuracy=1/2", "distance:accuracy=1.5"],
                               ("distance", "motor", "accuracy"))
    assert m[0, 1] == 3 and m[1, 0] == pytest.approx(1 / 3)
    assert m[1, 2] == pytest.approx(0.5) and m[2, 1] == pytest.approx(2)


@pytest.mark.parametrize("text,match", [
    ("1,3;1/3", "square"),                      # ragged
    ("1,3,5;1/3,1,9", "square"),                # not square
    ("1,3;3,1", "not reciprocal"),              # not reciprocal
    ("1,0;0,1", "positive"),                    # zero
    ("1,-3;-1/3,1", "positive"),                # negative
    ("1,nan;nan,1", "finite"),                  # NaN
    ("1,inf;0,1", "finite"),                    # infinity
    ("1", "at least 2"),                        # 1x1
    ("1,20;1/20,1", "outside Saaty"),           # beyond 9
    ("2,3;1/3,1", "diagonal"),                  # diagonal not 1
    ("1,x;1/3,1", "'x'"),                       # not a number
    ("1,1/0;0,1", "'1/0'"),                     # division by zero
])
def test_bad_matrices(text, match):
    with pytest.raises(AHPError, match=match):
        a = parse_matrix(text)
        ahp_weights(a, [f"c{i}" for i in range(a.shape[0])])


def test_too_large_matrix():
    with pytest.raises(AHPError, match="at most 10"):
        ahp_weights(np.ones((11, 11)), [f"c{i}" for i in range(11)])


@pytest.mark.parametrize("items,match", [
    (["distance:speed=3"], "unknown criterion 'speed'"),
    (["distance:motor"], "expected A:B=V"),
    (["distance:motor=3", "motor:distance=2"], "judged twice"),
    (["distance:distance=3"], "itself"),
    (["distance:motor=-2"], "positive"),
    (["distance:motor=3"], "missing"),
])
def test_bad_judgements(items, match):
    with pytest.raises(AHPError, match=match):
        matrix_from_judgements(items, CRITERIA)


def test_wrong_number_of_names_and_duplicates():
    with pytest.raises(AHPError, match="3 criteria names"):
        ahp_weights(np.ones((2, 2)), ("a", "b", "c"))
    with pytest.raises(AHPError, match="distinct"):
        ahp_weights(np.ones((2, 2)), ("a", "a"))
    with pytest.raises(AHPError, match="preset 16"):
        preset_weights(16)


def test_outside_scale_can_be_allowed():
    r = ahp_weights(parse_matrix("1,20;1/20,1"), ("a", "b"), allow_outside_scale=True)
    assert r.weights == pytest.approx([20 / 21, 1 / 21])
