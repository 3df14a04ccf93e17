"""Sessions open and close without hanging, also when the router has gone away."""

from __future__ import annotations

from services.common.bus import close_session, declare_alive, open_session
from tests.conftest import start_router, stop_router


def test_sessions_with_declarations_close_promptly(router):
    for i in range(20):
        session = open_session(router.endpoint)
        declare_alive(session, "closer", f"c{i}", "icub")
        session.declare_queryable("icub/closer/rpc", lambda q: q.drop())
        session.declare_subscriber("icub/closer/**", lambda s: None)
        assert close_session(session, timeout=3.0), f"close {i} hung"


def test_close_after_the_router_died_does_not_hang():
    router = start_router()
    try:
        session = open_session(router.endpoint)
        declare_alive(session, "orphan", None, "icub")
    finally:
        assert stop_router(router) == 0
    assert close_session(session, timeout=3.0)
