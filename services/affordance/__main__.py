"""Start the affordance service: ``python -m services.affordance``.

Serves ``icub/affordance/rpc`` (train, evaluate, predict, info) over the experience store in
``<AFFORD_DATA_DIR>/experience.sqlite``; models go to ``<AFFORD_DATA_DIR>/models/``.
"""

from __future__ import annotations

import sys

from services.affordance.service import Affordance
from services.common.config import ServiceConfig, load_config
from services.common.node import run_service


def main() -> int:
    config = load_config(ServiceConfig, "affordance")
    return run_service("affordance", config, Affordance)


if __name__ == "__main__":
    sys.exit(main())
