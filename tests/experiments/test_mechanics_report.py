"""The report's physical-model section, on made-up model-error rows (no solve): its
verdict follows the numbers, its table and figure are written."""

import csv

from crplan.experiments.mechanics_report import write


def _row(model, to_rigid, to_arc, not_converged=0):
    return {"model": model, "gravity": "gravity" in model, "payload_g": 0.0,
            "to_rigid_mean_mm": to_rigid, "to_rigid_max_mm": to_rigid + 10,
            "to_rigid_max_at_steps": [350, 350], "to_arc_mean_mm": to_arc,
            "to_arc_max_mm": to_arc + 0.5, "robot_tip_drop_mean_mm": 0.0,
            "robot_tip_drop_max_mm": 0.0, "not_converged": not_converged}


def _result(rows):
    return {"robot": "prototype", "steps_per_move": 350, "rigid_pairs": 18,
            "grid_points": 9, "rows": rows}


def test_the_verdict_names_the_nearer_model_and_counts_failed_solves(tmp_path):
    rows = [_row("cc arc", 80.0, 0.0), _row("cosserat, no gravity", 80.5, 0.6),
            _row("cosserat, gravity, 0 g", 80.4, 0.9, not_converged=2)]
    blocks = write(tmp_path, _result(rows))
    text = blocks[1][1]
    assert "the arc, not the rigid rod, is the model nearest" in text
    assert "within 1.40 mm" in text and "cosserat, gravity, 0 g the farthest" in text
    assert "at most 0.30 mm" in text and "did not converge: 2" in text
    with open(tmp_path / "model_error.csv") as f:
        assert [r["model"] for r in csv.DictReader(f)] == [r["model"] for r in rows]
    assert (tmp_path / "model_error.png").stat().st_size > 0


def test_a_rod_nearer_the_rigid_model_is_said_so(tmp_path):
    rows = [_row("cc arc", 80.0, 0.0), _row("cosserat, no gravity", 5.0, 70.0)]
    assert "not always the arc" in write(tmp_path, _result(rows))[1][1]


def _scene(scene, margin, clearance, no_path=False):
    return {"scene": scene, "margin_mm": margin, "no_path": no_path,
            **({} if no_path else {
                "plan_clearance_mm": clearance + 2, "arc_clearance_mm": clearance + 1,
                "cosserat_clearance_mm": clearance, "largest_backbone_deviation_mm": 4.5,
                "collision_free_on_cosserat": clearance >= 0, "not_converged": 0})}


def test_the_scenes_verdict_names_the_collisions_and_the_margin_that_clears_them(tmp_path):
    from crplan.experiments.mechanics_report import write_scenes

    rows = [_scene("open.json", 0.0, 150.0), _scene("narrow.json", 0.0, -1.6),
            _scene("open.json", 1.0, 150.0), _scene("narrow.json", 1.0, 5.6)]
    text = write_scenes(tmp_path, rows)[1][1]
    assert "with a 0 mm margin 1 of 2 plans collide or find no path (narrow)" in text
    assert "with a 1 mm margin all 2 plans stay clear" in text
    assert "collision-free under the Cosserat rod from a 1 mm margin on" in text
    assert "at most 4.50 mm apart" in text
    with open(tmp_path / "cosserat_scenes.csv") as f:
        assert [r["scene"] for r in csv.DictReader(f)] == [r["scene"] for r in rows]


def test_no_margin_that_clears_every_plan_is_said_so(tmp_path):
    from crplan.experiments.mechanics_report import write_scenes

    rows = [_scene("narrow.json", 0.0, -1.6), _scene("narrow.json", 1.0, 0.0, no_path=True)]
    text = write_scenes(tmp_path, rows)[1][1]
    assert "no margin tried makes every plan collision-free" in text


def test_a_real_scene_check_feeds_the_report_and_the_full_runs_manifest(tmp_path):
    """Where the parts meet: the rows ``plans_on_cosserat`` computes (one shipped scene,
    the sphere, planned and solved for real) are what ``write_scenes`` words and writes,
    and only a full run's manifest lists their file."""
    import json
    import shutil

    from crplan.experiments.mechanics_report import write_scenes
    from crplan.experiments.mechanics_scenes import plans_on_cosserat
    from crplan.experiments.paper import Settings
    from crplan.experiments.reproduce import FULL_RUN_FILES, make_manifest
    from crplan.experiments.whole_body_bench import SCENES, load_problems

    spec = load_problems(SCENES)
    spec["problems"] = [p for p in spec["problems"] if p["scene"] == "sphere.json"]
    folder = tmp_path / "scenes"
    folder.mkdir()
    (folder / "problems.json").write_text(json.dumps(spec))
    shutil.copy(SCENES / "sphere.json", folder)
    rows = plans_on_cosserat(steps_per_move=175, margin_mm=0.0, folder=folder)
    assert [r["scene"] for r in rows] == ["sphere.json"] and rows[0]["not_converged"] == 0
    blocks = write_scenes(tmp_path, rows)
    assert blocks[0][0] == "h3" and "with a 0 mm margin" in blocks[1][1]
    with open(tmp_path / "cosserat_scenes.csv") as f:
        written = next(csv.DictReader(f))
    assert float(written["cosserat_clearance_mm"]) == rows[0]["cosserat_clearance_mm"]
    assert "cosserat_scenes.csv" in make_manifest(Settings(), 1, {})["files"]
    assert not set(FULL_RUN_FILES) & set(make_manifest(Settings.quick(), 1, {})["files"])
