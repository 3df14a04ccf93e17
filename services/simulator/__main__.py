"""Start the simulator: ``python -m services.simulator`` (``AFFORD_INSTANCE=w2`` for a worker).

Serves ``icub/sim[/<i>]/rpc`` and ``icub/sim[/<i>]/scene`` and publishes
``icub/sim[/<i>]/state``; ``--engine mujoco`` (or ``AFFORD_ENGINE``) picks the physics
engine (pybullet by default); ``AFFORD_SIM_GUI=1`` opens the pybullet window.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

from services.common.config import ServiceConfig, load_config
from services.common.node import run_service
from services.simulator.service import Simulator
from sim.engine import ENGINES, EngineError, engine_name


@dataclasses.dataclass(frozen=True)
class SimConfig(ServiceConfig):
    """seed: the world's seed at start; sim_gui: open the pybullet window; state_hz: rate
    of the state stream while no request holds the world (Hz of wall time)."""

    seed: int = 0
    sim_gui: bool = False
    state_hz: float = 30.0
    engine: str = "pybullet"  # the physics engine: pybullet or mujoco (AFFORD_ENGINE)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m services.simulator")
    parser.add_argument("--engine", choices=ENGINES, help="the physics engine (AFFORD_ENGINE)")
    args = parser.parse_args(argv)
    if args.engine:
        os.environ["AFFORD_ENGINE"] = args.engine
    config = load_config(SimConfig, "simulator")
    try:  # an unknown engine is refused by name before the bus opens
        engine_name(config.engine)
    except EngineError as exc:
        print(f"simulator: {exc}", file=sys.stderr)
        return 2
    return run_service(
        "simulator",
        config,
        lambda node: Simulator(node, config.seed, config.sim_gui, config.state_hz, config.engine),
    )


if __name__ == "__main__":
    sys.exit(main())
