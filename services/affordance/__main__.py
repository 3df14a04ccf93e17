"""Start the affordance service: ``python -m services.affordance``.

Serves ``icub/affordance/rpc``: the experience store in
``<AFFORD_DATA_DIR>/experience.sqlite`` and the predictors, whose models go to
``<AFFORD_DATA_DIR>/models/``. Its ops: ``afford rpc icub/affordance/rpc help``.
"""

from __future__ import annotations

import dataclasses
import sys

from services.affordance.service import Affordance
from services.common.config import ServiceConfig, load_config
from services.common.node import run_service


@dataclasses.dataclass(frozen=True)
class AffordanceConfig(ServiceConfig):
    """store_max_mb: a cap on the experience store's size (0: none; a shared disk). A record
    that does not fit is refused with ``storage``, as on a full disk."""

    store_max_mb: float = 0.0


def main() -> int:
    config = load_config(AffordanceConfig, "affordance")
    return run_service("affordance", config, Affordance)


if __name__ == "__main__":
    sys.exit(main())
