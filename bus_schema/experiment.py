"""Messages of the experiment: its progress stream (``afford collect`` publishes it)."""

from __future__ import annotations

from bus_schema.header import Message
from bus_schema.registry import Port, register
from bus_schema.words import Effect


class Progress(Message, frozen=True, kw_only=True):
    """One update per stored interaction and one at the end of a run.

    run: the store's run name; done/total: planned interactions finished (stored, or
    already in the store when the run resumed); skipped: of those, found already stored;
    failed: attempts that errored and were retried; unseen: interactions stored without
    features because perception did not see the object before the behavior;
    rate: interactions per second since this collection started; eta: seconds left at that
    rate (-1 when unknown); labels: effect label -> count so far (this process's own);
    workers: instances taking part; finished: true on the last message of a run.
    """

    run: str
    done: int
    total: int
    skipped: int
    failed: int
    unseen: int
    rate: float
    eta: float
    labels: dict[Effect, int]
    workers: list[str]
    finished: bool = False

    SCHEMA = "experiment.Progress"
    VERSION = 1


EXPERIMENT_PROGRESS = register(
    Port(
        name="experiment.progress",
        template="{robot}/experiment/progress",
        kind="stream",
        service="experiment",
        users=("console",),
        doc="done/total, rate, ETA and label counts of a running collection",
        message=Progress,
    )
)
