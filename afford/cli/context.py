"""What every ``afford`` command is handed: the launcher's settings and, for the commands
that talk on the bus, one client session opened on first use and closed when the command
ends."""

from __future__ import annotations

import dataclasses

import zenoh

from afford.stack.launcher import LauncherConfig
from services.common.bus import close_session, open_session


class NoBus(RuntimeError):
    """The router could not be reached: the command is not run (exit status 1)."""


@dataclasses.dataclass
class Context:
    config: LauncherConfig
    _session: zenoh.Session | None = None

    @property
    def robot(self) -> str:
        return self.config.robot

    @property
    def session(self) -> zenoh.Session:
        """A client session on the router (a command's: no shared memory, see base_config)."""
        if self._session is None:
            try:
                self._session = open_session(self.config.router, shm=False)
            except Exception as exc:  # zenoh raises its own ZError, and OSError
                raise NoBus(str(exc)) from exc
        return self._session

    def close(self) -> None:
        if self._session is not None:
            session, self._session = self._session, None
            close_session(session, self.config.close_timeout)
