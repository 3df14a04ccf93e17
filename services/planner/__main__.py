"""Start the planner: ``python -m services.planner``.

Serves ``icub/planner/rpc`` (its ops: ``afford rpc icub/planner/rpc help``) and publishes
``icub/planner/progress``. It plans over the concept service's effect prototypes and the
affordance service's predictors, perceives through perception and acts through the
simulator (the instance in AFFORD_INSTANCE, default the unscaled one).
"""

from __future__ import annotations

import sys

from services.common.config import ServiceConfig, load_config
from services.common.node import run_service
from services.planner.service import Planner


def main() -> int:
    config = load_config(ServiceConfig, "planner")
    return run_service("planner", config, Planner)


if __name__ == "__main__":
    sys.exit(main())
