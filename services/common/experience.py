"""The experience store's interactions on the bus: conversion to and from the wire record,
and reading a whole run from the affordance service in chunks."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from bus_schema.affordance import InteractionRecord
from bus_schema.arrays import decode_array, encode_array
from core.experience import Interaction


def to_record(item: Interaction) -> InteractionRecord:
    return InteractionRecord(
        object=item.object,
        placement=item.placement,
        behavior=item.behavior,
        seed=item.seed,
        label=item.label,
        before=np.asarray(item.before, float).tolist(),
        after=np.asarray(item.after, float).tolist(),
        truth=item.truth,
        samples=encode_array(np.asarray(item.samples, "<f8").reshape(-1, 8)),
    )


def from_record(run: str, record: InteractionRecord) -> Interaction:
    samples = decode_array(record.samples, "interaction.samples", dtype="float64", shape=(None, 8))
    return Interaction(
        run=run,
        object=record.object,
        placement=record.placement,
        behavior=record.behavior,
        seed=record.seed,
        label=record.label,
        before=np.asarray(record.before, float),
        after=np.asarray(record.after, float),
        truth=record.truth,
        samples=np.asarray(samples, float).reshape(-1, 8),
    )


def iter_run(
    affordance,
    run: str = "",
    samples: bool = False,
    chunk: int = 500,
) -> tuple[str, list[str], Iterator[Interaction]]:
    """A run of the store through the affordance port (``Client.affordance``): its name
    (the newest when ``run`` is empty), its feature layout, and its interactions, fetched
    ``chunk`` at a time as the iterator is consumed. Raises RpcError (not_ready /
    not_found) as the service answers."""
    first = affordance.interactions(run=run, offset=0, limit=chunk, samples=samples, timeout=120)

    def items() -> Iterator[Interaction]:
        reply = first
        while True:
            for record in reply.items:
                yield from_record(reply.run, record)
            if reply.next < 0 or not reply.items:
                return
            reply = affordance.interactions(
                run=reply.run, offset=reply.next, limit=chunk, samples=samples, timeout=120
            )

    return first.run, list(first.layout), items()
