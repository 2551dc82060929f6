"""crplan: wear-aware motion planning for tendon-driven multi-section continuum robots.

Layers, lowest first (:data:`LAYERS`): a module imports from its own layer and lower
ones, never from a higher one (``tests/test_architecture.py`` checks every import).

- :mod:`crplan.errors`      -- the one exception tree
- :mod:`crplan.geometry`    -- section model, local environments, global environments
- :mod:`crplan.decision`    -- AHP weights, criteria, the multi-fitness function
- :mod:`crplan.planners`    -- GA-AHP, A*-AHP, optimal, Pareto and beyond-the-paper planners
- :mod:`crplan.wear`        -- the SQLite wear store
- :mod:`crplan.hardware`    -- the board protocol, simulated boards, driver, execution
- :mod:`crplan.robot`       -- a robot that plans, executes and records
- :mod:`crplan.app`         -- the application layer: requests normalised once, for the
  CLI and the web server alike
- :mod:`crplan.plots`       -- figures
- :mod:`crplan.experiments` -- the paper's experiments and lifetime simulation
- :mod:`crplan.web`         -- the browser viewer and the HTTP server
- :mod:`crplan.cli`         -- the ``crplan`` command

``crplan`` itself (this file), ``crplan.__main__`` and the package data
(:mod:`crplan.data`) stand outside the order.
"""

__version__ = "0.1.0"

#: The layers, lowest first; each is a module or package directly under ``crplan``.
#: A new layer is one entry here, in its place (and its line in the list above).
LAYERS: tuple[str, ...] = (
    "errors",
    "geometry",
    "decision",
    "planners",
    "wear",
    "hardware",
    "robot",
    "app",
    "plots",
    "experiments",
    "web",
    "cli",
)
