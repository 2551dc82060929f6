"""``crplan view``: a self-contained HTML file (plotly.js embedded, no network needed)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from crplan.errors import ParameterError
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.web.figure import robot_figure


def plotly_js() -> str:
    """The plotly.js bundle that ships with the plotly package."""
    return resources.files("plotly").joinpath("package_data/plotly.min.js").read_text()


def load_plans(files: Sequence[str | Path], n_sections: int
               ) -> list[tuple[str, list[list[int]]]]:
    """Plans written by ``crplan plan --json``."""
    plans = []
    for f in files:
        try:
            d = json.loads(Path(f).read_text())
            paths = [list(map(int, s["path"])) for s in d["sections"]]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ParameterError(f"plan file {str(f)!r}: expected the JSON of 'crplan plan "
                                 f"--json' ({exc})") from None
        if len(paths) != n_sections:
            raise ParameterError(f"plan file {str(f)!r} has {len(paths)} sections; the view "
                                 f"has {n_sections}")
        plans.append((f"{d.get('planner', Path(f).stem)} F={d.get('fitness', 0):.1f}", paths))
    return plans


def write_view(out: str | Path, genv: GlobalEnvironment, pose: Sequence[int] | None,
               plans: Sequence[tuple[str, Sequence[Sequence[int]]]],
               wear: Sequence[Any] | None, title: str) -> Path:
    fig = robot_figure(genv, pose, plans, wear, title)
    for plan_label, paths in plans:
        for k, (env, p) in enumerate(zip(genv.sections, paths)):
            bad = env.first_invalid_step(p)
            if bad is not None:
                raise ParameterError(f"plan {plan_label!r} section {k + 1} steps {bad[0]}->"
                                     f"{bad[1]} between points that are not neighbours")
    html = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{title}</title>
<script>{plotly_js()}</script></head>
<body style="font-family:sans-serif;margin:0">
<div id="view" style="width:100%;height:640px"></div>
<script>
const figure = {json.dumps(fig)};
Plotly.newPlot("view", figure.data, figure.layout, {{responsive: true}});
</script></body></html>"""
    target = Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(html)
    return target
