"""What the robot does when told (bus-free): a behavior ("push the ball left", "grasp
it"), an effect brought about ("knock over the tall box": the surest behavior, else the
planner's steps) and a move in steps ("move the cup left then forward", the planner's)."""

from __future__ import annotations

from bus_schema.sim import BEHAVIORS, EFFECTS, TOOL_BEHAVIORS
from core.tool_relations import PULL, PUSHES, can_do
from services.language.history import KEEP, Deed
from services.language.terms import (
    EFFECT_WORDS,
    OFFSETS,
    PAST,
    SURE,
    Clarify,
    Refusal,
    Seen,
    doing,
    percent,
)

#: the effect each behavior of the hand is for
AIM = {
    "push-left": "moved-left", "push-right": "moved-right", "push-forward": "moved-forward",
    "pull": "pulled", "top-grasp": "grasped", "side-grasp": "grasped",
}  # fmt: skip
#: a push -> the same push made with a held tool (``sim.tool``)
WITH_TOOL = {b.removeprefix("tool-"): b for b in TOOL_BEHAVIORS}
#: a tool push -> the move it is made to cause
TOOL_MOVES = {tool: AIM[push] for push, tool in WITH_TOOL.items()}


def hand_behaviors(word: str) -> list[str]:
    """The behaviors a clause's verb names: "push" the three pushes, "grasp" both grasps,
    "" (none said) all six, else the one named."""
    if not word:
        return list(BEHAVIORS)
    if word == "push":
        return ["push-left", "push-right", "push-forward"]
    if word == "grasp":
        return ["top-grasp", "side-grasp"]
    return [word]


def tool_behaviors(behavior: str, per: dict | None = None) -> list[str]:
    """The tool behaviors a verb of the grammar means ("push": every push; "pull": the pull
    with a hook, ``sim.hook``), those the tool predictions ``per`` have when given; Refusal
    for a grasp, which a held tool cannot do, and for none predicted."""
    if behavior == "push":
        meant = list(PUSHES)
    elif behavior in WITH_TOOL:
        meant = [WITH_TOOL[behavior]]
    else:
        raise Refusal("I cannot grasp with a tool in my hand: I push or pull with it.")
    return meant if per is None else learned(per, meant)


def tool_phrase(behavior: str, object_id: int, tool_id: int, past: bool = False) -> str:
    """'push object 1 left with object 2' for tool-push-left, 'pull object 1 with object 2'
    for tool-pull (``past``: 'pushed', 'pulled')."""
    verb = "pull" if behavior == PULL else "push"
    way = "" if behavior == PULL else " " + behavior.removeprefix("tool-push-")
    return f"{verb}{'ed' if past else ''} object {object_id}{way} with object {tool_id}"


def learned(per: dict, behaviors: list[str]) -> list[str]:
    """Those of ``behaviors`` the tool predictor has a model of; Refusal when none."""
    known = [b for b in behaviors if b in per]
    if not known:
        raise Refusal(
            f"I have not learned to {behaviors[0].removeprefix('tool-')} with a tool yet."
        )
    return known


class Actions:
    """The commands of ``answer.Answerer`` (which provides ``robot``, ``effects``, and
    ``deeds`` and ``said``: each command done is remembered, ``history``)."""

    def _did(self, seen: Seen, behaviors, effects, aim: str, tool: Seen | None = None) -> None:
        self.deeds.append(Deed(seen.id, tuple(behaviors), tuple(effects), aim, self.said,
                               seen.at, tool.id if tool is not None else 0))  # fmt: skip
        del self.deeds[:-KEEP]

    def act(self, seen: Seen, behavior: str) -> str:
        if behavior == "push":
            raise Clarify(f"Which way shall I push object {seen.id}: left, right or forward?")
        if behavior == "grasp":
            per = self.effects(seen)
            column = EFFECTS.index("grasped")
            behavior = max(("top-grasp", "side-grasp"), key=lambda b: per[b][column])
        if behavior not in BEHAVIORS:
            raise Refusal(f"I cannot {behavior}.")
        effect = self.robot.do(behavior, seen.id)
        self._did(seen, [behavior], [effect], doing(behavior, f"object {seen.id}"))
        return f"I did {behavior} on object {seen.id}: {PAST[effect]}."

    def act_with(self, seen: Seen, behavior: str, tool: Seen) -> str:
        """Push (or pull) ``seen`` with ``tool``; a push with no direction takes the one the
        tool predictor gives the likeliest to move the object its way."""
        options = tool_behaviors(behavior)
        if tool.features is not None and can_do(tool.features, options[0]) is False:
            if options[0] == PULL:
                raise Refusal(f"I cannot pull with object {tool.id}: it looks straight to me, "
                              "with no hook to pull with.")  # fmt: skip
            raise Refusal(f"I cannot push with object {tool.id}: it looks like a hook to me; "
                          "a hook pulls.")  # fmt: skip
        if len(options) > 1:
            per = self.tool_effects(seen, tool)
            options = learned(per, options)
            options = [max(options, key=lambda b: per[b][EFFECTS.index(TOOL_MOVES[b])])]
        effect = self.robot.do_with(options[0], seen.id, tool.id)
        self._did(seen, options, [effect], tool_phrase(options[0], seen.id, tool.id), tool)
        done = tool_phrase(options[0], seen.id, tool.id, past=True)
        return f"I {done}: {PAST[effect]}."

    def ranked(self, seen: Seen, effect: str) -> list[tuple[float, str]]:
        """(probability of ``effect``, behavior) for every behavior, likeliest first."""
        column = EFFECTS.index(effect)
        per = self.effects(seen)
        return sorted(((float(p[column]), b) for b, p in per.items()), reverse=True)

    def bring_about(self, seen: Seen, effect: str) -> str:
        """Do what most likely makes ``effect`` happen to the object: the best behavior when
        one gives it with at least ``SURE``, else the planner's steps; stop when it happened."""
        p, best = self.ranked(seen, effect)[0]
        goal = EFFECT_WORDS[effect]
        steps = [best] if p >= SURE else self.robot.plan_effect(seen.id, effect)
        if not steps:
            return f"Nothing I can do makes object {seen.id} {goal} (best: {best}, {percent(p)})."
        done, did, happenings = [], [], []
        aim = f"make object {seen.id} {goal}"
        for behavior in steps:
            happened = self.robot.do(behavior, seen.id)
            done.append(f"{behavior} ({PAST[happened]})")
            did.append(behavior)
            happenings.append(happened)
            if happened == effect:
                self._did(seen, did, happenings, aim)
                return f"I did {' then '.join(done)} on object {seen.id}: done."
        self._did(seen, did, happenings, aim)
        return f"I did {' then '.join(done)} on object {seen.id}, but it did not {goal}."

    def move(
        self,
        seen: Seen,
        directions: tuple[str, ...],
        tool: Seen | None = None,
        amounts: tuple[float, ...] = (),
    ) -> str:
        """Move the object in steps (the planner's; with ``tool``, it may push with it),
        each direction ``OFFSETS``' step times its amount (1 unless said: "a bit" 0.5)."""
        lines = []
        for k, direction in enumerate(directions):
            amount = amounts[k] if amounts else 1.0
            dx, dy = (amount * d for d in OFFSETS[direction])
            try:
                success, behaviors, why = self.robot.move(
                    seen.id, dx, dy, tool.id if tool is not None else 0
                )
            except Refusal as exc:
                lines.append(f"could not move object {seen.id} {direction}: {exc}")
                break
            steps = " then ".join(behaviors) or "nothing"
            if behaviors:
                self._did(seen, behaviors, (), f"move object {seen.id} {direction}", tool)
            if success:
                lines.append(f"moved object {seen.id} {direction} ({steps})")
            else:
                lines.append(f"tried to move object {seen.id} {direction} ({steps}) but {why}")
                break
        return "I " + "; then I ".join(lines) + "."
