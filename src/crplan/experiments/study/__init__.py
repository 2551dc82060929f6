"""Studies: grids of lifetime simulations run on Dask, resumable, one Parquet file a cell.

A study is declared in TOML (:mod:`~crplan.experiments.study.spec`), expanded into cells
that each know their own seed, run on a ``dask.distributed`` cluster
(:mod:`~crplan.experiments.study.runner`), and written cell by cell into a folder
(:mod:`~crplan.experiments.study.store`) that a killed run resumes from.
:mod:`~crplan.experiments.study.report` summarises a folder with bootstrap intervals over
seeds and paired tests.
"""

from __future__ import annotations

from crplan.experiments.study.spec import Cell, StudySpec, load_spec, parse_spec

__all__ = ["Cell", "StudySpec", "load_spec", "parse_spec"]
