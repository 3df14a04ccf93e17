"""Affordance ports -> the experience store (``storage``: its five ops) and the
per-behavior predictors (``predictors``: their seven), one port: ``icub/affordance/rpc``."""

from __future__ import annotations

from bus_schema import affordance as msg
from services.affordance.predictors import Predictors
from services.affordance.storage import StoreOps
from services.common.node import Node


class Affordance:
    """The store and the predictors behind the one port; the predictors read the store."""

    def __init__(self, node: Node):
        self.node = node
        self.store = StoreOps(node)
        self.predictors = Predictors(node, self.store)
        node.rpc(msg.AFFORDANCE_RPC, {**self.store.handlers(), **self.predictors.handlers()})
