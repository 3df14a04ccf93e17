"""Start the simulator: ``python -m services.simulator`` (``AFFORD_INSTANCE=w2`` for a worker).

Serves ``icub/sim[/<i>]/rpc`` and ``icub/sim[/<i>]/scene`` and publishes
``icub/sim[/<i>]/state``; ``AFFORD_SIM_GUI=1`` opens the pybullet window.
"""

from __future__ import annotations

import dataclasses
import sys

from services.common.config import ServiceConfig, load_config
from services.common.node import run_service
from services.simulator.service import Simulator


@dataclasses.dataclass(frozen=True)
class SimConfig(ServiceConfig):
    """seed: the world's seed at start; sim_gui: open the pybullet window; state_hz: rate
    of the state stream while no request holds the world (Hz of wall time)."""

    seed: int = 0
    sim_gui: bool = False
    state_hz: float = 30.0


def main() -> int:
    config = load_config(SimConfig, "simulator")
    return run_service(
        "simulator",
        config,
        lambda node: Simulator(node, config.seed, config.sim_gui, config.state_hz),
    )


if __name__ == "__main__":
    sys.exit(main())
