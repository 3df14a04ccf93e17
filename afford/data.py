"""Deprecated: the notebook loader moved to ``afford.experiment.data``; ``from afford import
load_run`` is its front door. This module goes in the next release."""

import warnings

from afford.experiment.data import load_run, read_parquet  # noqa: F401

warnings.warn(
    "afford.data is deprecated: use `from afford import load_run` (afford.experiment.data)",
    DeprecationWarning,
    stacklevel=2,
)
