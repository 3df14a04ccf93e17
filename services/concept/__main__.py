"""Start the concept service: ``python -m services.concept``.

Serves ``icub/concept/rpc`` over the affordance service's experience store and
predictors; models go to ``<AFFORD_DATA_DIR>/models/concept-*``. Its ops: ``afford rpc
icub/concept/rpc help``.
"""

from __future__ import annotations

import sys

from services.common.config import ServiceConfig, load_config
from services.common.node import run_service
from services.concept.service import Concept


def main() -> int:
    config = load_config(ServiceConfig, "concept")
    return run_service("concept", config, Concept)


if __name__ == "__main__":
    sys.exit(main())
