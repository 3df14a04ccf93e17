"""Start perception: ``python -m services.perception`` (one per Kinect instance).

Reads ``icub/kinect[/<i>]/depth`` and ``icub/calibration[/<i>]/transform``; publishes
``icub/perception[/<i>]/objects``; serves ``.../layout`` and ``.../rpc`` (``afford rpc
icub/perception/rpc help``).
"""

from __future__ import annotations

import dataclasses
import os
import sys

# One BLAS thread, set before numpy loads: the pipeline's matrices are small (3 x 3 per
# point, 6 x 6 per quadric), where a second thread costs more than it gives on 2 cores.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from services.common.config import ServiceConfig, load_config  # noqa: E402
from services.common.node import run_service  # noqa: E402
from services.perception.pipeline import PipelineSettings  # noqa: E402
from services.perception.service import Perception  # noqa: E402


@dataclasses.dataclass(frozen=True)
class PerceptionConfig(ServiceConfig):
    """voxel: grid size (m); cluster_eps: DBSCAN radius (m); max_extent: clusters larger
    than this (m) are a hand or arm, not an object; lazy: follow the Kinect's depth stream
    only while something subscribes to the objects stream (snapshots never depend on it;
    an unwatched Kinect then renders only what snapshots grab)."""

    voxel: float = 0.008
    cluster_eps: float = 0.025
    max_extent: float = 0.30
    lazy: bool = True


def main() -> int:
    config = load_config(PerceptionConfig, "perception")
    settings = PipelineSettings(
        voxel=config.voxel, cluster_eps=config.cluster_eps, max_extent=config.max_extent
    )
    return run_service("perception", config, lambda node: Perception(node, settings, config.lazy))


if __name__ == "__main__":
    sys.exit(main())
