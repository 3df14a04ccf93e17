"""The afford command line (the local launcher and the YARP-like bus tools), and the names a
script or a notebook starts from:

- ``Client``: every RPC port of the contract as typed calls (``Client("tcp/127.0.0.1:7447")``);
- ``load_run``: a stored run as a pandas DataFrame (``pip install 'afford[data]'``);
- ``AffordanceEnv`` and ``ENV_ID``: the gymnasium environment (``pip install 'afford[gym]'``;
  importing either registers ``gymnasium.make(ENV_ID)``).

Each is imported on first use, so the CLI's start-up stays light."""

from __future__ import annotations

__all__ = ["ENV_ID", "AffordanceEnv", "Client", "load_run"]

#: the gymnasium id of the environment (``afford.experiment.gym``)
ENV_ID = "afford/Affordance-v0"

_LAZY = {
    "Client": ("services.common.client", "Client"),
    "load_run": ("afford.experiment.data", "load_run"),
    "AffordanceEnv": ("afford.experiment.gym", "AffordanceEnv"),
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        module, attribute = _LAZY[name]
        return getattr(importlib.import_module(module), attribute)
    raise AttributeError(f"module 'afford' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
