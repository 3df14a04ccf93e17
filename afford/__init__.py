"""The afford command line (the local launcher and the YARP-like bus tools), and the typed
client for scripts and notebooks: ``from afford import Client``."""


def __getattr__(name: str):
    if name == "Client":  # imported on first use: the CLI's start-up stays light
        from services.common.client import Client

        return Client
    raise AttributeError(f"module 'afford' has no attribute {name!r}")
