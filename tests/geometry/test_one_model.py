"""One robot model (issues 25/26): a workspace whose model decides how its sections
compose is composed that way everywhere; the arc model (cc) by its tip frames (SPEC §10),
the same kinematics as the whole body among obstacles."""

import numpy as np
import pytest

from crplan.app.session import EnvironmentSpec
from crplan.errors import ParameterError
from crplan.geometry.body import Body
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.geometry.scene import Scene


@pytest.mark.parametrize("index", [(75, 40), (0, 120), (60, 60), (3, 117)])
def test_cc_tips_are_the_whole_bodys(index):
    genv = EnvironmentSpec("cc", sections=2).build()
    assert genv.composition == "rotate"
    body = Body(genv.sections[0], 2, Scene.from_dict({"obstacles": []}))
    assert np.allclose(genv.tip(index), body.backbone_of_indices(index)[-1], atol=1e-9)


def test_the_issues_configuration():
    genv = EnvironmentSpec("cc", sections=2).build()
    assert np.allclose(genv.tip([75, 40]), [-17.494, 19.713, 258.102], atol=1e-3)


def test_composition_option_only_for_the_paper_environments():
    with pytest.raises(ParameterError, match="tip frames"):
        EnvironmentSpec("cc", sections=2, composition="translate").build()
    assert EnvironmentSpec(1, sections=2, composition="rotate").build().composition == "rotate"
    assert EnvironmentSpec(1, sections=2).build().composition == "translate"


def test_a_stored_translation_of_cc_is_read_as_its_model():
    env = build_environment("cc")
    assert GlobalEnvironment.uniform(env, 2, "translate").composition == "rotate"
