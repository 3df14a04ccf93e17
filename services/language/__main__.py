"""Start the language service: ``python -m services.language``.

Serves ``icub/language/rpc`` (its ops: ``afford rpc icub/language/rpc help``). Reads the
table through the simulator and perception (the instance in AFFORD_INSTANCE), names
objects with the concept service, predicts with the affordance service and moves objects
with the planner.
"""

from __future__ import annotations

import dataclasses
import sys

from services.common.config import ServiceConfig, load_config
from services.common.node import run_service
from services.language.service import Language


@dataclasses.dataclass(frozen=True)
class LanguageConfig(ServiceConfig):
    """noun_model / adjective_model: which learned models name objects: ``auto`` (the
    default: per target, the model the learner ranked first by objects never seen), or one
    by name (A48-NL, A8-NL, SNL, AS-NL, A48M-NL / A48-AL, A8-AL, SAL, AS-AL, A48M-AL; the
    thesis's are the A48 ones)."""

    noun_model: str = "auto"
    adjective_model: str = "auto"


def main() -> int:
    config = load_config(LanguageConfig, "language")
    return run_service(
        "language",
        config,
        lambda node: Language(node, config.noun_model, config.adjective_model),
    )


if __name__ == "__main__":
    sys.exit(main())
