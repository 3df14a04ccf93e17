"""The robot's memory of what it did when told (bus-free): each command's behaviors, on which
object, what happened, where perception saw the object before, and the sentence that asked
for it; and the answers drawn from it: what it did ("what did you do to the ball?"), why
("why did you push the box left?") and undoing the last move (the planner moves the object
back to where it was seen before).

The memory is the language service's own (one per service process, shared by its clients),
in memory, the last ``KEEP`` deeds of the table as it is: a reset table (the simulator's
``reset``, whose ids then name other objects) and a restart start it anew, and an answer
says "since I was last started" where that matters.
"""

from __future__ import annotations

import dataclasses
import math

from bus_schema.language import Meaning
from services.language.terms import PAST, Refusal, Seen

KEEP = 100  # deeds remembered
#: m: an object within this of where it was is back already (about perception's noise)
BACK = 0.02
#: a verb of the grammar said in the past ("the objects I pushed")
PAST_VERB = {"push": "pushed", "pull": "pulled", "grasp": "grasped"}
#: effects a move cannot take back
FOR_GOOD = {"knocked": "it fell over", "disappeared": "it is gone"}


@dataclasses.dataclass(frozen=True)
class Deed:
    """One command carried out: its ``behaviors`` in order and the effect each had where
    known (``effects``: "" for a planner's step, whose own effect is not reported), on
    object ``object_id`` (with ``tool_id``, pushed with that object), which perception saw
    at ``before``; ``aim``: what it was for, in words ("push object 2 left", "move object 2
    left"); ``said``: the sentence that asked for it, as read."""

    object_id: int
    behaviors: tuple[str, ...]
    effects: tuple[str, ...]
    aim: str
    said: str
    before: tuple[float, float] | None = None
    tool_id: int = 0

    def told(self, on: bool = True) -> str:
        """The deed in words: "push-left (it moved left) on object 1" (``on``: with its
        object)."""
        steps = [
            f"{b} ({PAST[e]})" if e else b
            for b, e in zip(self.behaviors, self.effects or ("",) * len(self.behaviors),
                            strict=True)
        ]  # fmt: skip
        tool = f" with object {self.tool_id}" if self.tool_id else ""
        done = " then ".join(steps) or "nothing"
        return f"{done} on object {self.object_id}{tool}" if on else f"{done}{tool}"


def matches(deed: Deed, behavior: str) -> bool:
    """Whether ``deed`` did ``behavior`` ("push": any push, by hand or with a tool)."""
    if not behavior:
        return True
    if behavior in ("push", "grasp"):
        return any(behavior in b for b in deed.behaviors)
    return any(b in (behavior, f"tool-{behavior}") for b in deed.behaviors)


def what_did(deeds: list[Deed], meaning: Meaning, seen: Seen | None) -> str:
    """What the robot did: last (nothing asked of), to ``seen``, or with ``behavior``."""
    if not deeds:
        return "I have not done anything yet (since I was last started)."
    behavior = meaning.behavior
    if seen is None and not behavior:
        return f"Last, I did {deeds[-1].told()}, when you said '{deeds[-1].said}'."
    found = [d for d in deeds if (seen is None or d.object_id == seen.id) and matches(d, behavior)]
    if seen is not None and behavior:  # "did you pull object 2?"
        if not found:
            return f"No: I have not done {behavior} on object {seen.id}."
        return f"Yes: I did {listing(found)}."
    if seen is not None:  # "what did you do to the ball?", "where did the ball go?"
        if not found:
            return f"I have done nothing to object {seen.id}."
        done = "; ".join(d.told(on=False) for d in found[-5:])
        done += f"; and {len(found) - 5} before" if len(found) > 5 else ""
        return f"To object {seen.id} I did {done}.{moved(found[0], seen)}"
    ids = sorted({d.object_id for d in found})
    if not ids:
        return f"I have not done {behavior} on anything."
    listed = ", ".join(f"object {i}" for i in ids)
    verb = PAST_VERB.get(behavior, f"did {behavior} on")
    return f"The objects I {verb}: {listed} ({listing(found)})."


def listing(deeds: list[Deed], most: int = 5) -> str:
    """The last ``most`` deeds in words, with how many came before."""
    said = "; ".join(d.told() for d in deeds[-most:])
    return said if len(deeds) <= most else f"{said}; and {len(deeds) - most} before"


def moved(first: Deed, seen: Seen) -> str:
    """Where the object is now against where perception saw it before the first deed."""
    if first.before is None or seen.at is None:
        return ""
    dx, dy = seen.at[0] - first.before[0], seen.at[1] - first.before[1]
    if math.hypot(dx, dy) < BACK:
        return " It is about where it was before."
    parts = []
    if abs(dy) >= BACK:
        parts.append(f"{100 * abs(dy):.0f} cm to my {'right' if dy > 0 else 'left'}")
    if abs(dx) >= BACK:  # x points behind the robot
        parts.append(f"{100 * abs(dx):.0f} cm {'closer to me' if dx > 0 else 'farther from me'}")
    return f" I see it {' and '.join(parts)} of where it was before."


def why(deeds: list[Deed], meaning: Meaning, seen: Seen | None) -> str:
    """Why it did a behavior: the command that asked for it."""
    found = [d for d in deeds if (seen is None or d.object_id == seen.id)
             and matches(d, meaning.behavior)]  # fmt: skip
    if not found:
        what = f"{meaning.behavior or 'anything'}" + (f" on object {seen.id}" if seen else "")
        return f"I have not done {what}."
    deed = found[-1]
    step = "" if len(deed.behaviors) == 1 else f" ({len(deed.behaviors)} steps: {deed.told()})"
    return f"To {deed.aim}{step}: you asked me to, saying '{deed.said}'."


def last_command(deeds: list[Deed]) -> Deed:
    """The last command's deeds on its object as one ("push it left twice": both pushes,
    from where the object was before the first): the deeds at the end of ``deeds`` asked
    by the same sentence."""
    last = deeds[-1]
    run = [last]
    for deed in reversed(deeds[:-1]):
        if deed.said != last.said or deed.object_id != last.object_id:
            break
        run.insert(0, deed)
    behaviors = tuple(b for d in run for b in d.behaviors)
    effects = tuple(e for d in run for e in (d.effects or ("",) * len(d.behaviors)))
    return dataclasses.replace(run[0], behaviors=behaviors, effects=effects)


def undo_move(deed: Deed, now: Seen) -> tuple[float, float]:
    """The move that takes ``deed``'s object back to where perception saw it before (dx,
    dy, m); Refusal when no move can (it fell over, it is gone, it was not seen)."""
    lost = [FOR_GOOD[e] for e in deed.effects if e in FOR_GOOD]
    if lost:
        raise Refusal(f"I cannot undo that: {lost[-1]}, and no behavior of mine takes that back.")
    if deed.before is None or now.at is None:
        raise Refusal(f"I cannot undo that: I do not see where object {deed.object_id} was or is.")
    return deed.before[0] - now.at[0], deed.before[1] - now.at[1]


KINDS = ("history", "why", "undo")


def needs_table(meaning: Meaning) -> bool:
    """Whether the clause is answered from the table as well as the record: an undo (where
    the object is now) or a question naming an object (which one it is, where it went);
    "what did you do?" and "which objects did you push?" are the record alone."""
    return meaning.kind == "undo" or meaning.ref is not None


def answer(mind, meaning: Meaning, scene: list[Seen]) -> str:
    """A ``history``, ``why`` or ``undo`` clause, by ``mind`` (the ``answer.Answerer``: its
    ``deeds``, its resolver and its robot)."""
    seen = mind.resolve(meaning.ref, scene) if meaning.ref is not None else None
    if meaning.kind == "history":
        return what_did(mind.deeds, meaning, seen)
    if meaning.kind == "why":
        return why(mind.deeds, meaning, seen)
    return undo(mind, seen, scene)


def undo(mind, seen: Seen | None, scene: list[Seen]) -> str:
    """Move the object of the last deed (on ``seen`` if named) back to where it was seen."""
    found = [d for d in mind.deeds if seen is None or d.object_id == seen.id]
    if not found:
        raise Refusal("I have not done anything to undo" + (f" to object {seen.id}." if seen
                      else " (since I was last started)."))  # fmt: skip
    deed = last_command(found)
    now = next((s for s in scene if s.id == deed.object_id), None)
    if now is None:
        raise Refusal(f"I cannot undo that: object {deed.object_id} is no longer on the table.")
    dx, dy = undo_move(deed, now)
    if math.hypot(dx, dy) < BACK:
        return f"Object {deed.object_id} is where it was before already."
    success, behaviors, why_not = mind.robot.move(deed.object_id, dx, dy)
    mind.deeds.append(Deed(deed.object_id, tuple(behaviors), (), f"put object "
                           f"{deed.object_id} back where it was", mind.said, now.at))  # fmt: skip
    del mind.deeds[:-KEEP]
    steps = " then ".join(behaviors) or "nothing"
    if success:
        return f"I moved object {deed.object_id} back where it was ({steps})."
    return f"I tried to move object {deed.object_id} back ({steps}) but {why_not}."
