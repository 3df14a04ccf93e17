"""Start the calibration service: ``python -m services.calibration`` (one per Kinect).

Serves ``icub/calibration[/<i>]/rpc`` (``afford rpc icub/calibration/rpc help``) and
``.../transform`` (queryable, and published when it changes); keeps the transform in
``<data_dir>/calibration/<i>.json``.
"""

from __future__ import annotations

import sys

from services.calibration.service import Calibration
from services.common.config import ServiceConfig, load_config
from services.common.node import run_service


def main() -> int:
    config = load_config(ServiceConfig, "calibration")
    return run_service("calibration", config, Calibration)


if __name__ == "__main__":
    sys.exit(main())
