"""Start the language service: ``python -m services.language``.

Serves ``icub/language/rpc`` (ask). Reads the table through the simulator and perception
(the instance in AFFORD_INSTANCE), names objects with the concept service, predicts with
the affordance service and moves objects with the planner.
"""

from __future__ import annotations

import dataclasses
import sys

from services.common.config import ServiceConfig, load_config
from services.common.node import run_service
from services.language.service import Language


@dataclasses.dataclass(frozen=True)
class LanguageConfig(ServiceConfig):
    """noun_model / adjective_model: which learned models name objects (A48-NL, A8-NL,
    SNL / A48-AL, A8-AL, SAL)."""

    noun_model: str = "A48-NL"
    adjective_model: str = "A48-AL"


def main() -> int:
    config = load_config(LanguageConfig, "language")
    return run_service(
        "language",
        config,
        lambda node: Language(node, config.noun_model, config.adjective_model),
    )


if __name__ == "__main__":
    sys.exit(main())
