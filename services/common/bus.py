"""Zenoh sessions, publishers and liveliness: one session per process, client mode.

A Zenoh session does not survive ``fork``: open it after any process is started, and
start child processes with ``spawn`` (multiprocessing) or exec (subprocess).
"""

from __future__ import annotations

import json
import logging
import os
import threading
import time
from typing import Any

import zenoh

from bus_schema import keys
from bus_schema.codec import encode
from bus_schema.header import Header, Message
from services.common import stats

log = logging.getLogger("afford.bus")

CONGESTION = {"block": zenoh.CongestionControl.BLOCK, "drop": zenoh.CongestionControl.DROP}
#: Each session's shared-memory pool for large messages on one host (Zenoh's default is 16
#: MiB): every process that receives from a session maps its pool, so a router between six
#: pairs of peers passing 1.5 MB frames grew to 160 MB with the default and to 78 MB with
#: this, at the same latency (2026-12-18; 39 MB with shared memory off, at 4.5x the latency
#: and twice the CPU per frame). Frames are at most 1.5 MB.
SHM_POOL_BYTES = 4 * 1024 * 1024
#: Zenoh's shared memory for the services' sessions: off unless ``AFFORD_SHM=1``. With it on,
#: a thesis-size collection (2,478 interactions, ``bench_soak.py``) left each perception's
#: C heap 10-12 MB larger after 2,478 than after 250 (Python's heap flat under tracemalloc)
#: and the router's resident size at 95 MiB; with it off, perceptions +2-7 MB resident and
#: the router 37-38 MiB. Alone, 12,000 gets of a 600 kB reply grew a session's live C heap
#: by 10.5 MB with it (levelling off after about 5,000) and by 0.7 MB without (2026-12-24).
SHM_ENV = "AFFORD_SHM"


def shm_wanted() -> bool:
    """Whether the services' sessions use shared memory (``AFFORD_SHM=1``; default off)."""
    return os.environ.get(SHM_ENV, "0").strip() == "1"


def base_config(shm: bool | None = None) -> zenoh.Config:
    """The Zenoh config every session starts from: the JSON5 file named by
    ``AFFORD_ZENOH_CONFIG`` (TLS, access control, anything Zenoh takes), else Zenoh's
    defaults; with ``AFFORD_ZENOH_USER`` / ``AFFORD_ZENOH_PASSWORD``, the credentials this
    process authenticates with (a router checks them against its dictionary file).
    ``shm``: shared memory for large messages (None: ``shm_wanted()``, off by default; see
    ``SHM_ENV``). A command's short-lived session never takes it: a receiver keeps a
    sender's pool mapped after the sender has gone, so each command that sent through the
    router left up to the pool's 4 MiB resident in the router and in the services it spoke
    to (measured: RssShmem +3-4 MiB per `afford collect` in both, 2026-12-18)."""
    path = os.environ.get("AFFORD_ZENOH_CONFIG", "")
    conf = zenoh.Config.from_file(path) if path else zenoh.Config()
    if not path:
        conf.insert_json5(
            "transport/shared_memory/transport_optimization/pool_size", str(SHM_POOL_BYTES)
        )
    if not (shm_wanted() if shm is None else shm):
        conf.insert_json5("transport/shared_memory/enabled", "false")
    user = os.environ.get("AFFORD_ZENOH_USER", "")
    if user:
        conf.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
        password = os.environ.get("AFFORD_ZENOH_PASSWORD", "")
        conf.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    return conf


def client_config(router: str, shm: bool | None = None) -> zenoh.Config:
    """Client-mode config that connects to ``router`` only (multicast scouting off);
    ``shm``: as ``base_config``'s."""
    conf = base_config(shm)
    conf.insert_json5("mode", json.dumps("client"))
    conf.insert_json5("connect/endpoints", json.dumps([router]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    return conf


def router_config(listen: list[str]) -> zenoh.Config:
    """Router-mode config listening on ``listen`` (multicast scouting off)."""
    conf = base_config()
    conf.insert_json5("mode", json.dumps("router"))
    conf.insert_json5("listen/endpoints", json.dumps(listen))
    conf.insert_json5("scouting/multicast/enabled", "false")
    return conf


def open_session(router: str, attempts: int = 0, shm: bool | None = None) -> zenoh.Session:
    """Open a client session to ``router``; retry every 0.5 s up to ``attempts`` extra times.
    ``shm=False`` for a command's short-lived session (``base_config``).

    Raises zenoh.ZError with the endpoint in the message when the router is unreachable.
    """
    for attempt in range(attempts + 1):
        try:
            return zenoh.open(client_config(router, shm))
        except zenoh.ZError as exc:
            if attempt == attempts:
                raise zenoh.ZError(f"cannot reach the Zenoh router at {router}: {exc}") from None
            time.sleep(0.5)
    raise AssertionError("unreachable")


def close_session(session: zenoh.Session, timeout: float) -> bool:
    """Close ``session`` in a helper thread; give up after ``timeout`` seconds.

    Some Zenoh versions hang on close; a stopping service must not hang with them.
    Returns True when the close finished in time.
    """
    done = threading.Event()

    def _close() -> None:
        try:
            session.close()
        except Exception:  # closing a broken session is best-effort
            log.debug("session close raised", exc_info=True)
        finally:
            done.set()

    threading.Thread(target=_close, name="zenoh-close", daemon=True).start()
    if not done.wait(timeout):
        log.warning("Zenoh session did not close within %.1f s; exiting anyway", timeout)
        return False
    return True


def make_header(message_type: type[Message], seq: int, source: str, sim_time: float = -1.0):
    """The header of a ``message_type`` message stamped now."""
    return Header(
        schema=message_type.SCHEMA,
        version=message_type.VERSION,
        seq=seq,
        stamp=time.time(),
        source=source,
        sim_time=sim_time,
    )


class StreamPublisher:
    """Publishes typed messages on one key, filling in the header (schema, seq, stamp).

    congestion: ``block`` for commands and events (never dropped: the publisher waits),
    ``drop`` for frames (the newest matters; receivers count drops from ``seq``).
    """

    def __init__(
        self,
        session: zenoh.Session,
        key: str,
        message_type: type[Message],
        source: str,
        congestion: str = "block",
    ):
        self.key = key
        self.message_type = message_type
        self.source = source
        self.seq = 0
        self._lock = threading.Lock()
        self._pub = session.declare_publisher(
            key,
            congestion_control=CONGESTION[congestion],
            reliability=zenoh.Reliability.RELIABLE,
        )

    def header(self, sim_time: float = -1.0) -> Header:
        """The next header; each call takes a new sequence number."""
        with self._lock:
            seq = self.seq
            self.seq += 1
        return make_header(self.message_type, seq, self.source, sim_time)

    def publish(self, sim_time: float = -1.0, **fields: Any) -> Message:
        """Build ``message_type(header=..., **fields)``, publish it and return it."""
        message = self.message_type(header=self.header(sim_time), **fields)
        self._pub.put(encode(message))
        stats.published(self.key)
        return message

    def publish_message(self, message: Message) -> None:
        """Publish a message built by the caller (its header from ``header()``)."""
        self._pub.put(encode(message))
        stats.published(self.key)

    def has_subscribers(self) -> bool:
        """True while some subscriber on the bus matches this key (Zenoh matching status),
        so a producer can skip work nobody would receive."""
        return bool(self._pub.matching_status.matching)

    def undeclare(self) -> None:
        self._pub.undeclare()


def declare_alive(session: zenoh.Session, service: str, instance: str | None, robot: str):
    """Declare the liveliness token ``<robot>/alive/<service>/<instance>``."""
    return session.liveliness().declare_token(keys.alive(service, instance, robot))


def alive_instances(session: zenoh.Session, robot: str = keys.ROBOT, timeout: float = 2.0):
    """(service, instance) of every live token, sorted."""
    found = set()
    for reply in session.liveliness().get(keys.alive_all(robot), timeout=timeout):
        if reply.ok is not None:
            _, service, instance = keys.parse_alive(str(reply.ok.key_expr))
            found.add((service, instance))
    return sorted(found)


def live_instances(
    session: zenoh.Session, service: str, robot: str = keys.ROBOT
) -> list[str | None]:
    """The live instances of ``service`` as a ``Client`` names them (None: the unscaled
    one), sorted."""
    found = {i for s, i in alive_instances(session, robot) if s == service}
    return [None if i == keys.MAIN else i for i in sorted(found)]
