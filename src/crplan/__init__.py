"""crplan: wear-aware motion planning for tendon-driven multi-section continuum robots.

Layers (lower never import higher):

- :mod:`crplan.geometry`  -- section model, local environments, global environments
- :mod:`crplan.decision`  -- AHP weights, criteria, the multi-fitness function
- :mod:`crplan.planners`  -- GA-AHP, A*-AHP, optimal, Pareto and beyond-the-paper planners
- :mod:`crplan.wear`      -- the SQLite wear store
- :mod:`crplan.robot`     -- a robot that plans, executes and records
- :mod:`crplan.experiments` -- the paper's experiments and lifetime simulation
- :mod:`crplan.plots`     -- figures
- :mod:`crplan.cli`       -- the ``crplan`` command
"""

__version__ = "0.1.0"
