"""``crplan view``: a self-contained HTML file (plotly.js embedded, no network needed).

Every string that reaches the page is escaped: the title as HTML text, the figure as
JSON whose ``<``, ``>`` and ``&`` are written as ``\\u003c`` etc., so that no plan file
(its planner name is the user's text) can close the script element.
"""

from __future__ import annotations

import html as html_text
import json
import math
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


def script_json(data: Any) -> str:
    """JSON safe inside a ``<script>`` element: ``<``, ``>``, ``&`` and the line
    separators JavaScript treats as line ends are written as escapes.

    Examples
    --------
    >>> text = script_json({"name": "</script>"})
    >>> "<" in text, json.loads(text)["name"]
    (False, '</script>')
    """
    text = json.dumps(data, allow_nan=False)
    for c, e in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026"),
                 ("\u2028", "\\u2028"), ("\u2029", "\\u2029")):
        text = text.replace(c, e)
    return text


def load_plans(files: Sequence[str | Path], genv: GlobalEnvironment
               ) -> list[tuple[str, list[list[int]]]]:
    """Plans written by ``crplan plan --json``, checked: the file's size, its JSON, one
    path per section of whole numbers that are points of the view's environment (and of
    its kind, when the plan names it), a finite fitness, a planner name of text."""
    from crplan.app.validate import check_input_file

    plans = []
    for f in files:
        where = f"plan file {str(f)!r}"
        check_input_file(f, "plan file")
        try:
            d = json.loads(Path(f).read_text(encoding="utf-8"))
            sections = d["sections"]
            paths = [list(s["path"]) for s in sections]
        except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
            raise ParameterError(f"{where}: expected the JSON of 'crplan plan --json' "
                                 f"({type(exc).__name__}: {str(exc)[:100]})") from None
        if len(paths) != genv.n_sections:
            raise ParameterError(f"{where} has {len(paths)} sections; the view has "
                                 f"{genv.n_sections}")
        kind = d.get("environment")
        if kind is not None and str(kind) != str(genv.sections[0].kind):
            raise ParameterError(f"{where} was planned in Environment {kind!r}; the view "
                                 f"shows Environment {genv.sections[0].kind}")
        for k, (env, path) in enumerate(zip(genv.sections, paths)):
            if not path or not all(isinstance(i, int) and not isinstance(i, bool) and
                                   0 <= i < env.n_points for i in path):
                raise ParameterError(f"{where} section {k + 1}: expected a path of point "
                                     f"indices 0..{env.n_points - 1}")
        plans.append((plan_label(d, f, where), paths))
    return plans


def plan_label(d: dict[str, Any], f: str | Path, where: str) -> str:
    """A plan file's legend label, ``"<planner> F=<fitness>"`` (the planner's name
    defaults to the file's stem), its two fields checked."""
    planner = d.get("planner", Path(f).stem)
    fitness = d.get("fitness", 0)
    if not isinstance(planner, str) or len(planner) > 200:
        raise ParameterError(f"{where}: planner {str(planner)[:80]!r}: expected a name")
    if (isinstance(fitness, bool) or not isinstance(fitness, (int, float))
            or not math.isfinite(fitness)):
        raise ParameterError(f"{where}: fitness {fitness!r}: expected a finite number")
    return f"{planner} F={fitness:.1f}"


def write_view(out: str | Path, genv: GlobalEnvironment, pose: Sequence[int] | None,
               plans: Sequence[tuple[str, Sequence[Sequence[int]]]],
               wear: Sequence[Any] | None, title: str) -> Path:
    from crplan.app.validate import check_output_file

    target = check_output_file(out, "out", (".html", ".htm"))
    for plan_label, paths in plans:
        for k, (env, p) in enumerate(zip(genv.sections, paths)):
            bad = env.first_invalid_step(p)
            if bad is not None:
                raise ParameterError(f"plan {plan_label!r} section {k + 1} steps {bad[0]}->"
                                     f"{bad[1]} between points that are not neighbours")
    fig = robot_figure(genv, pose, plans, wear, title)
    return write_figure(target, fig, title)


def write_figure(out: str | Path, fig: dict[str, Any], title: str) -> Path:
    """A plotly figure dict (``data``, ``layout``, optionally ``frames``: an animation)
    as a self-contained HTML file."""
    from crplan.app.validate import check_output_file

    target = check_output_file(out, "out", (".html", ".htm"))
    html = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{html_text.escape(title)}</title>
<script>{plotly_js()}</script></head>
<body style="font-family:sans-serif;margin:0">
<div id="view" style="width:100%;height:{int(fig["layout"].get("height", 620)) + 20}px"></div>
<script>
const figure = {script_json(fig)};
Plotly.newPlot("view", {{data: figure.data, layout: figure.layout,
                        frames: figure.frames || [], config: {{responsive: true}}}});
</script></body></html>"""
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(html, encoding="utf-8")
    return target
