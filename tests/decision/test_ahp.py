import csv
from pathlib import Path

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
)
from crplan.errors import AHPError, InconsistentJudgements

DATA = Path(__file__).parents[1] / "data"
PAPER = "1,3,5;1/3,1,9;1/5,1/9,1"


def test_paper_example_weights_and_cr():
    r = ahp_weights(parse_matrix(PAPER), ("a", "b", "c"), allow_inconsistent=True)
    assert np.round(r.weights, 3).tolist() == [0.589, 0.344, 0.067]
    assert r.cr == pytest.approx(0.28, abs=0.005)
    assert not r.consistent


def test_paper_example_is_an_error_by_default():
    with pytest.raises(InconsistentJudgements, match=r"0\.280.*a:c=5"):
        ahp_weights(parse_matrix(PAPER), ("a", "b", "c"))


def test_consistent_matrix_has_zero_cr():
    r = ahp_weights(parse_matrix("1,2,4;1/2,1,2;1/4,1/2,1"), ("a", "b", "c"))
    assert r.cr == pytest.approx(0, abs=1e-9)
    assert r.weights == pytest.approx([4 / 7, 2 / 7, 1 / 7])


def test_geometric_mean_option():
    r = ahp_weights(parse_matrix("1,2,4;1/2,1,2;1/4,1/2,1"), ("a", "b", "c"),
                    method="geometric_mean")
    assert r.weights == pytest.approx([4 / 7, 2 / 7, 1 / 7])


def test_random_index_table():
    assert RANDOM_INDEX == (0, 0, 0.58, 0.90, 1.12, 1.24, 1.32, 1.41, 1.45, 1.49)


def test_table3_presets_match_the_paper_file():
    rows = list(csv.DictReader((DATA / "table3_weights.csv").open()))
    assert len(rows) == 15
    for r in rows:
        assert preset_weights(int(r["combination"])).tolist() == [float(r[c]) for c in CRITERIA]
    assert preset_weights(15).tolist() == [1, 1, 1, 1]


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
