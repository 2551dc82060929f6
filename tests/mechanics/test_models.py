"""The model registry and the grid comparison."""

import numpy as np
import pytest

from crplan.errors import ParameterError
from crplan.mechanics import MODEL_NAMES
from crplan.mechanics.compare import compare_models, motor_grid
from crplan.mechanics.models import MODELS, make_model, register_model
from crplan.mechanics.robot import load_robot


def test_the_cli_names_are_the_registry():
    assert MODEL_NAMES == tuple(MODELS)


def test_a_taken_name_is_refused():
    class Other(MODELS["cc"]):
        name = "cc"

    with pytest.raises(ParameterError, match="taken"):
        register_model(Other)


def test_the_grid_is_serpentine_and_spans_the_range():
    grid = motor_grid(load_robot("prototype"), section=1, steps_per_move=70)
    assert grid.shape == (121, 4) and np.all(grid[:, :2] == 0)
    steps = np.abs(np.diff(grid, axis=0)).sum(axis=1)
    assert np.all(steps == 70)  # neighbours: one move of one motor
    assert grid[:, 2:].min() == -350 and grid[:, 2:].max() == 350


def test_gravity_and_payload_move_the_cosserat_tip_down():
    """With gravity and 100 g at the tip every Cosserat tip of the grid is lower than
    without (the cc arcs, which carry no weight, do not move)."""
    robot = load_robot("prototype")
    light = compare_models(robot, ("cosserat", "cc"), steps_per_move=350, use_cache=False)
    heavy = compare_models(robot, ("cosserat", "cc"), gravity=True, payload_g=100,
                           steps_per_move=350, use_cache=False)
    assert heavy["not_converged"] == {"cosserat": 0, "cc": 0}
    assert np.all(np.array(heavy["tips_mm"]["cosserat"])[:, 2]
                  < np.array(light["tips_mm"]["cosserat"])[:, 2])
    np.testing.assert_array_equal(heavy["tips_mm"]["cc"], light["tips_mm"]["cc"])


def test_one_model_is_no_comparison():
    with pytest.raises(ParameterError, match="2 or more distinct"):
        compare_models("prototype", ("cc", "cc"))
    assert make_model("cosserat", "prototype").get_params()["model"] == "cosserat"


def test_a_comparison_is_kept_on_disk_and_recomputed_when_an_input_changes(
        tmp_path, monkeypatch):
    monkeypatch.setenv("CRPLAN_CACHE_DIR", str(tmp_path))
    first = compare_models("prototype", steps_per_move=350)
    assert first["from_cache"] is False
    assert len(list((tmp_path / "mechanics").glob("compare-*.json"))) == 1

    from crplan.mechanics import compare as compare_module

    def no_solve(*args, **kwargs):
        raise AssertionError("recomputed a cached comparison")

    monkeypatch.setattr(compare_module, "_compare", no_solve)
    again = compare_models("prototype", steps_per_move=350)
    assert again["from_cache"] is True
    assert {k: v for k, v in again.items() if k != "from_cache"} == {
        k: v for k, v in first.items() if k != "from_cache"}
    with pytest.raises(AssertionError, match="recomputed"):  # another load: another key
        compare_models("prototype", steps_per_move=350, gravity=True)
    (next((tmp_path / "mechanics").glob("compare-*.json"))).write_text("{broken")
    monkeypatch.undo()
    monkeypatch.setenv("CRPLAN_CACHE_DIR", str(tmp_path))
    assert compare_models("prototype", steps_per_move=350)["from_cache"] is False


def test_the_model_error_tables_arc_row_is_geometrys_comparison():
    """The cc row against the rigid rod is SPEC §10's comparison of geometry's own
    modules (constant_curvature.compare_models on Environment 1), at a coarse grid."""
    from crplan.geometry.constant_curvature import compare_models as geometry_compare
    from crplan.geometry.section import SectionParameters
    from crplan.geometry.two_stage import TwoStageEnvironment
    from crplan.mechanics.model_error import model_error_text, prototype_model_error

    table = prototype_model_error(steps_per_move=175, payloads_g=(), use_cache=False)
    expected = geometry_compare(TwoStageEnvironment.build(SectionParameters(
        steps_per_move=175)))
    arc = table["rows"][0]
    assert arc["model"] == "cc arc" and table["rigid_pairs"] == expected["pairs"]
    assert arc["to_rigid_mean_mm"] == pytest.approx(expected["mean_mm"], abs=1e-9)
    assert arc["to_rigid_max_mm"] == pytest.approx(expected["max_mm"], abs=1e-9)
    assert [r["not_converged"] for r in table["rows"]] == [0, 0]
    assert len(model_error_text(table)) == 2 + 2
