"""The robot's mechanics (SPEC §11): robot descriptions and the models that turn tendon
forces or motor steps into the backbone's shape -- the geometry layer's physics.

- :mod:`crplan.mechanics.robot`        -- robot descriptions (JSON), checked once
- :mod:`crplan.mechanics.model`        -- the models' contract: loads, solution, base class
- :mod:`crplan.mechanics.cosserat`     -- the Cosserat rod (Rucker and Webster 2011)
- :mod:`crplan.mechanics.cc`           -- constant-curvature arcs (SPEC §10's model)
- :mod:`crplan.mechanics.displacement` -- motor steps -> tendon displacements -> tensions
- :mod:`crplan.mechanics.models`       -- the model registry
- :mod:`crplan.mechanics.compare`      -- models against each other over a motor grid
"""

#: The registered models' names (:data:`crplan.mechanics.models.MODELS`; kept here so
#: that the CLI's parser imports no model and no numba: a test keeps the two equal).
MODEL_NAMES: tuple[str, ...] = ("cosserat", "cc")
