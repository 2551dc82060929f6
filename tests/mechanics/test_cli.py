"""``crplan model``: its JSON, its text with units, and bad input as one line, exit 2."""

import json

import pytest

from tests.cli_runner import run


def test_solve_json_has_the_documented_fields(capsys):
    code, out, _ = run(capsys, "model", "solve", "--robot", "tdcr-example",
                       "--tendon-forces", "4,0,0,0,2,0", "--json")
    assert code == 0
    data = json.loads(out)
    for key in ("tip_mm", "tip_frame", "backbone_mm", "tensions_n", "converged",
                "residual", "seconds"):
        assert key in data
    assert data["converged"] is True
    assert [round(x, 1) for x in data["tip_mm"]] == [127.6, 143.5, 336.4]
    assert len(data["tip_frame"]) == 4 and len(data["backbone_mm"]) == 21


def test_solve_text_says_its_units(capsys):
    code, out, _ = run(capsys, "model", "solve", "--robot", "prototype", "--motor-steps",
                       "350,0,0,0", "--model", "cc")
    assert code == 0
    assert "mm" in out and "tensions (N)" in out and "converged: yes" in out


def test_a_solve_that_does_not_converge_exits_1(capsys, monkeypatch):
    from crplan.mechanics import cosserat

    original = cosserat.CosseratModel.__init__

    def one_iteration(self, robot, **options):
        original(self, robot, max_iterations=1)

    monkeypatch.setattr(cosserat.CosseratModel, "__init__", one_iteration)
    code, out, _ = run(capsys, "model", "solve", "--robot", "tdcr-example",
                       "--tendon-forces", "8,0,0,0,6,0", "--json")
    assert code == 1
    assert json.loads(out)["converged"] is False


@pytest.mark.parametrize("argv,named", [
    (["--robot", "nope", "--tendon-forces", "1"], "robot 'nope'"),
    (["--robot", "prototype", "--tendon-forces", "1,2"], "expected 8 numbers"),
    (["--robot", "prototype", "--tendon-forces", "1,0,0,0,0,0,0,-1"], "cannot push"),
    (["--robot", "prototype", "--motor-steps", "400,0,0,0"], "+-350"),
    (["--robot", "prototype", "--motor-steps", "1,0,0,0", "--model", "fem"], "model 'fem'"),
    (["--robot", "prototype", "--motor-steps", "1,0,0,0", "--model", "cc", "--gravity"],
     "no gravity"),
    (["--robot", "tdcr-example", "--motor-steps", "1"], "has no motors"),
    (["--robot", "tdcr-example", "--tendon-forces", "1,0,0,0,0,0", "--tip-force", "1,2"],
     "tip force (N)"),
    (["--robot", "tdcr-example", "--tendon-forces", "1,x"], "comma-separated numbers"),
    (["--robot", "prototype", "--motor-steps", "0,0,0,0", "--payload-g", "50"],
     "without gravity"),
    (["--robot", "prototype", "--motor-steps", "0,0,0,0", "--gravity", "--payload-g", "-1"],
     "payload = -1.0 g"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, named):
    code, out, err = run(capsys, "model", "solve", *argv)
    assert code == 2 and out == ""
    assert named in err and err.count("\n") == 1


def test_a_bad_description_file_is_one_line(capsys, tmp_path):
    path = tmp_path / "robot.json"
    path.write_text(json.dumps({"sections": [{"length_mm": 100, "disks": 0,
                                              "tendons_mm": [[5, 0]]}],
                                "backbone": {"radius_mm": 1, "youngs_modulus_gpa": 54,
                                             "poisson_ratio": 0.3}}))
    code, _, err = run(capsys, "model", "solve", "--robot", str(path), "--tendon-forces", "1")
    assert code == 2 and "sections[0].disks = 0" in err and err.count("\n") == 1


def test_compare_over_a_coarse_grid_with_a_figure(capsys, tmp_path):
    figure = tmp_path / "compare.png"
    code, out, err = run(capsys, "model", "compare", "--robot", "prototype",
                         "--steps-per-move", "175", "--json", "--figure", str(figure),
                         "--no-progress", "--no-cache")
    assert code == 0 and figure.stat().st_size > 0
    data = json.loads(out)
    assert data["pairs"] == 25 and data["not_converged"] == {"cosserat": 0, "cc": 0}
    assert 0 < data["mean_mm"] <= data["max_mm"] < 10  # no gravity: the models nearly agree
    assert len(data["where"]["motor_steps"]) == 4


@pytest.mark.parametrize("argv,named", [
    (["--steps-per-move", "100"], "divisor"),
    (["--section", "3"], "section 3"),
    (["--models", "cosserat,cosserat"], "2 or more distinct"),
    (["--models", "cosserat,fem"], "model 'fem'"),
    (["--payload-g", "20"], "without gravity"),
])
def test_compare_refuses_bad_input_before_its_progress_bar(capsys, argv, named):
    code, out, err = run(capsys, "model", "compare", "--robot", "prototype", *argv)
    assert code == 2 and out == ""
    assert named in err and err.count("\n") == 1 and "motor grid" not in err
