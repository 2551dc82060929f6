"""Weights from a preset, judgements or a vector: one function, the values the CLI and
the web server computed before it existed, and one-line errors."""

import math

import numpy as np
import pytest

from crplan.app.weights import (
    ahp_from_judgements,
    check_weights,
    distance_only_weights,
    is_distance_only,
    normalise_judgements,
    resolve_weights,
)
from crplan.decision.ahp import ahp_weights, matrix_from_judgements, preset_weights
from crplan.decision.criteria import DEFAULT_CRITERIA
from crplan.errors import AHPError, CrplanError, InconsistentJudgements, ParameterError


def _old_cli_judgements(items):
    """What ``cli.common.weights_from`` did with --judgement (before the app layer)."""
    m = matrix_from_judgements(items, DEFAULT_CRITERIA, fill_equal=True)
    return [float(w) for w in ahp_weights(m, DEFAULT_CRITERIA).weights]


def _old_web_judgements(pairs):
    """What ``web.server._weights_from_judgements`` did (before the app layer)."""
    items = {tuple(s.strip() for s in k.split(":")): float(v) for k, v in pairs.items()}
    m = matrix_from_judgements(items, DEFAULT_CRITERIA, fill_equal=True)
    return [float(w) for w in ahp_weights(m, DEFAULT_CRITERIA).weights]


@pytest.mark.parametrize("combination", range(1, 16))
def test_presets_are_table_3(combination):
    assert resolve_weights(preset=combination) == [float(w) for w in
                                                    preset_weights(combination)]


def test_nothing_given_is_combination_15():
    assert resolve_weights() == [float(w) for w in preset_weights(15)] == [1.0] * 4


JUDGEMENTS = [
    ["distance:motor=3"],
    ["distance:motor=3", "distance:mechanical=5", "motor:accuracy=1/3"],
    ["accuracy:distance=2", "mechanical:motor=2"],
]


@pytest.mark.parametrize("items", JUDGEMENTS)
def test_the_three_shapes_of_judgements_give_the_old_weights(items):
    strings = resolve_weights(judgements=items)
    pairs = {}
    for item in items:
        pair, value = item.split("=")
        a, b = pair.split(":")
        num, _, den = value.partition("/")
        pairs[(a, b)] = float(num) / float(den or 1)
    by_tuple = resolve_weights(judgements=pairs)
    by_text = resolve_weights(judgements={f"{a}:{b}": v for (a, b), v in pairs.items()})
    assert strings == _old_cli_judgements(items)
    assert by_text == pytest.approx(_old_web_judgements(
        {f"{a}:{b}": v for (a, b), v in pairs.items()}), abs=0, rel=1e-12)
    assert by_tuple == pytest.approx(strings, rel=1e-12)
    assert by_text == pytest.approx(strings, rel=1e-12)
    assert math.isclose(sum(strings), 1.0)


def test_empty_judgements_are_all_equal():
    assert resolve_weights(judgements={}) == pytest.approx([0.25] * 4)


def test_a_weight_vector_is_kept_as_floats():
    assert resolve_weights(weights=[1, 0, 0, 2]) == [1.0, 0.0, 0.0, 2.0]
    assert resolve_weights(weights=np.array([0.5, 0.5, 0, 0])) == [0.5, 0.5, 0.0, 0.0]


def test_other_criteria_by_name():
    assert resolve_weights(weights=[1, 2], criteria=("distance", "accuracy")) == [1.0, 2.0]
    w = resolve_weights(judgements={"accuracy:distance": 3}, criteria=("distance", "accuracy"))
    assert w == pytest.approx([0.25, 0.75])
    assert resolve_weights(criteria=("motor",)) == [1.0]


def test_inconsistency_is_checked_and_can_be_allowed():
    cyclic = {"distance:motor": 9, "motor:mechanical": 9, "mechanical:distance": 9}
    with pytest.raises(InconsistentJudgements, match="consistency ratio"):
        resolve_weights(judgements=cyclic)
    w = resolve_weights(judgements=cyclic, allow_inconsistent=True)
    assert all(x >= 0 for x in w) and math.isclose(sum(w), 1.0)
    r = ahp_from_judgements(cyclic, allow_inconsistent=True)
    assert r.cr > 0.1 and not r.consistent


def test_normalised_judgements():
    assert normalise_judgements({"distance : motor": "1/4"}) == {("distance", "motor"): 0.25}
    assert normalise_judgements("distance:motor=2") == {("distance", "motor"): 2.0}


BAD = [
    ({"weights": [1, 1]}, ParameterError, "weights [1, 1]: expected 4"),
    ({"weights": [1, -1, 0, 0]}, ParameterError, "weights [1, -1, 0, 0]: expected 4 finite"),
    ({"weights": [1, float("nan"), 0, 0]}, ParameterError, "finite numbers >= 0"),
    ({"weights": [1, "x", 0, 0]}, ParameterError, "weights [1, 'x', 0, 0]"),
    ({"preset": 0}, AHPError, "preset 0: expected a Table 3 combination 1..15"),
    ({"preset": 3, "criteria": ("distance", "motor")}, ParameterError, "preset 3: Table 3"),
    ({"preset": 3, "weights": [1, 1, 1, 1]}, ParameterError, "preset and weights"),
    ({"judgements": ["distance:speed=3"]}, AHPError, "unknown criterion 'speed'"),
    ({"judgements": ["distance>motor=3"]}, AHPError, "expected A:B=V"),
    ({"judgements": {"distance-motor": 3}}, AHPError, "judgement 'distance-motor': expected A:B"),
    ({"judgements": {"distance:motor": "lots"}}, AHPError, "distance:motor='lots'"),
    ({"judgements": {"distance:motor": -1}}, AHPError, "expected a positive number"),
    ({"judgements": {"distance:motor": 3, "motor:distance": 2}}, AHPError, "judged twice"),
    ({"judgements": {("distance", "motor", "x"): 3}}, AHPError, "expected A:B"),
]


@pytest.mark.parametrize("kwargs,kind,needle", BAD)
def test_errors_are_one_line_and_name_the_value(kwargs, kind, needle):
    with pytest.raises(kind) as info:
        resolve_weights(**kwargs)
    assert isinstance(info.value, CrplanError)
    message = str(info.value)
    assert needle in message and "\n" not in message


def test_check_weights_names_the_criteria():
    with pytest.raises(ParameterError, match=r"one per criterion \(distance,accuracy\)"):
        check_weights([1], ("distance", "accuracy"))


def test_distance_only():
    assert distance_only_weights() == (1.0, 0.0, 0.0, 0.0)
    assert distance_only_weights(("motor", "distance")) == (0.0, 1.0)
    assert is_distance_only((1, 0, 0, 0)) and is_distance_only((2.5, 0, 0, 0))
    assert not is_distance_only((1, 0, 0.1, 0)) and not is_distance_only((0, 0, 0, 0))
    with pytest.raises(ParameterError, match="no 'distance' criterion"):
        distance_only_weights(("motor",))
