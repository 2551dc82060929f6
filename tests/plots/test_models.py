"""``crplan env compare-models --figure``: the rigid-rod against the constant-curvature
tips drawn per motor-position pair, with a histogram of the distances."""

import json
import xml.etree.ElementTree as ET

import matplotlib.image as mpimg
import numpy as np
import pytest

from crplan.geometry.constant_curvature import compare_models
from crplan.geometry.environments import build_environment
from crplan.plots.models import model_distances
from tests.cli_runner import run


@pytest.mark.parametrize("kind", [1, 2])
def test_distances_are_the_compared_models(kind):
    env = build_environment(kind)
    steps, rod, arc, d = model_distances(env)
    summary = compare_models(env)
    assert d.size == summary["pairs"] == len(steps)
    assert d.mean() == pytest.approx(summary["mean_mm"])
    assert d.max() == pytest.approx(summary["max_mm"])
    # the largest pair as compare-models lists it, tip by tip
    top = summary["largest"][0]
    k = int(np.argmax(d))
    assert rod[k].tolist() == pytest.approx(top["rigid_tip_mm"])
    assert arc[k].tolist() == pytest.approx(top["cc_tip_mm"])


def test_png_figure_is_a_valid_image(capsys, tmp_path):
    out = tmp_path / "sub" / "models.png"
    code, stdout, err = run(capsys, "env", "compare-models", "--env", "1", "--figure",
                            str(out), "--json")
    assert code == 0, err
    assert json.loads(stdout)["figure"] == str(out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = mpimg.imread(out)
    assert image.ndim == 3 and image.shape[0] > 400 and image.shape[1] > 800
    assert image[..., :3].std() > 0.05  # something is drawn, not a blank canvas


def test_svg_figure_marks_mean_max_and_the_largest(capsys, tmp_path):
    out = tmp_path / "models.svg"
    code, stdout, err = run(capsys, "env", "compare-models", "--env", "2", "--figure", str(out))
    assert code == 0, err
    assert "mean 77.4 mm" in stdout and "max 131.5 mm" in stdout
    ET.parse(out)  # well-formed XML
    text = out.read_text()
    summary = compare_models(build_environment(2))
    # matplotlib writes text as glyph paths; the labels' strings appear in its comments
    for label in (f"mean {summary['mean_mm']:.1f} mm", f"max {summary['max_mm']:.1f} mm",
                  "1: motors ({}, {}) steps".format(*summary["largest"][0]["motor_steps"])):
        assert label in text, label


@pytest.mark.parametrize("bad, says", [
    ("figure.txt", "expected a file name ending in .png, .pdf, .svg"),
    ("", "expected a file name ending in"),
    ("a-file/x.png", "is a file, not a folder"),
    ("a-folder.png", "is a folder"),
])
def test_bad_figure_paths_are_one_line_errors_and_nothing_is_written(capsys, tmp_path, bad,
                                                                     says):
    (tmp_path / "a-file").write_text("x")
    (tmp_path / "a-folder.png").mkdir()
    before = sorted(p.name for p in tmp_path.rglob("*"))
    target = str(tmp_path / bad) if bad else ""
    code, stdout, err = run(capsys, "env", "compare-models", "--env", "1", "--figure", target)
    assert code == 2
    assert stdout == "" and err.count("\n") == 1 and says in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
