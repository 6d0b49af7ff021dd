"""Design studies: many runs of the regulator from one TOML spec, on Dask.

>>> from thermoreg import studies
>>> spec = studies.load_spec("studies/k-sweep/spec.toml")      # checked before anything runs
>>> result = studies.run_study(spec, "out/k-sweep")              # LocalCluster, one worker per core
>>> result.table[["regulator.K", "error_mean_30_50"]]

The command ``thermoreg-study SPEC --out DIR [--scheduler tcp://HOST:PORT] [--workers N]`` does
the same from the shell (thermoreg.studies.cli).
"""

from .metrics import columns, run_one
from .runner import StudyResult, read_parts, run_study
from .spec import Spec, SpecError, averaged_parameters, expand, load_spec

__all__ = [
    "Spec",
    "SpecError",
    "StudyResult",
    "averaged_parameters",
    "columns",
    "expand",
    "load_spec",
    "read_parts",
    "run_one",
    "run_study",
]
