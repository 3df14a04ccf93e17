"""Deprecated: the gymnasium environment moved to ``afford.experiment.gym``; ``from afford
import AffordanceEnv, ENV_ID`` is its front door. This module goes in the next release."""

import warnings

from afford.experiment.gym import AffordanceEnv  # noqa: F401  (registers the id)

warnings.warn(
    "afford.gym is deprecated: use `from afford import AffordanceEnv, ENV_ID` "
    "(afford.experiment.gym)",
    DeprecationWarning,
    stacklevel=2,
)
