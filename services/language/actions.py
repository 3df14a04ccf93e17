"""What the robot does when told (bus-free): a behavior ("push the ball left", "grasp
it"), an effect brought about ("knock over the tall box": the surest behavior, else the
planner's steps) and a move in steps ("move the cup left then forward", the planner's)."""

from __future__ import annotations

from bus_schema.sim import BEHAVIORS, EFFECTS
from services.language.terms import (
    EFFECT_WORDS,
    OFFSETS,
    PAST,
    SURE,
    Clarify,
    Refusal,
    Seen,
    percent,
)


class Actions:
    """The commands of ``answer.Answerer`` (which provides ``robot`` and ``effects``)."""

    @staticmethod
    def _behaviors(word: str) -> list[str]:
        if word == "push":
            return ["push-left", "push-right", "push-forward"]
        if word == "grasp":
            return ["top-grasp", "side-grasp"]
        return [word]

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
        return f"I did {behavior} on object {seen.id}: {PAST[effect]}."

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
        done = []
        for behavior in steps:
            happened = self.robot.do(behavior, seen.id)
            done.append(f"{behavior} ({PAST[happened]})")
            if happened == effect:
                return f"I did {' then '.join(done)} on object {seen.id}: done."
        return f"I did {' then '.join(done)} on object {seen.id}, but it did not {goal}."

    def move(self, seen: Seen, directions: tuple[str, ...]) -> str:
        lines = []
        for direction in directions:
            dx, dy = OFFSETS[direction]
            try:
                success, behaviors, why = self.robot.move(seen.id, dx, dy)
            except Refusal as exc:
                lines.append(f"could not move object {seen.id} {direction}: {exc}")
                break
            steps = " then ".join(behaviors) or "nothing"
            if success:
                lines.append(f"moved object {seen.id} {direction} ({steps})")
            else:
                lines.append(f"tried to move object {seen.id} {direction} ({steps}) but {why}")
                break
        return "I " + "; then I ".join(lines) + "."
