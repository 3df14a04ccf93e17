"""The grammar's parse tree -> the contract's ``Meaning`` objects (lark's ``Transformer``):
references, directions and amounts, instruments, and each form's clause
(``services.language.grammar`` holds the forms)."""

from __future__ import annotations

import dataclasses

from lark import Token, Transformer

from services.language.lexicon import (
    ADJECTIVES,
    AMOUNTS,
    COMPARATIVE,
    DIRECTIONS,
    EFFECT_GOALS,
    GRADED,
    MIRROR,
    OUTCOMES,
    PLURALS,
)
from services.language.meaning import Meaning, NotUnderstood, Ref, ref_words
from services.language.where import PLACE_SAID, PlaceRules, Where

#: number words said for a count or an object's number ("object two", "three times")
NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5}
#: a push's direction -> the behavior ("back": a pull brings it back; none said: a push)
PUSH_WAY = {"left": "push-left", "right": "push-right", "forward": "push-forward",
            "back": "pull", "": "push"}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class _Dir:
    """A direction in the robot's frame and how far ("a bit": 0.5 of a step) while parsed."""

    way: str
    amount: float = 1.0


@dataclasses.dataclass(frozen=True)
class _Kind:
    """A grasp's kind said after its object ("from the top", "from the side")."""

    kind: str


@dataclasses.dataclass(frozen=True)
class _Times:
    """How many times a command is done, while it is parsed ("twice")."""

    count: int


@dataclasses.dataclass(frozen=True)
class _Tool:
    """The instrument of a clause while it is parsed ("with the thin cylinder")."""

    ref: Ref


class ToMeaning(PlaceRules, Transformer):
    """A parse tree -> the clauses it means (a list of ``Meaning``)."""

    def ref_number(self, items):  # "object 2", "object two", "number 3"
        said = str(items[0]) if items else "one"
        return Ref(number=int(said) if said.isdigit() else NUMBERS[said])

    def ref_one(self, _):  # "object one" ("one" is also "the tall one")
        return Ref(number=1)

    def ref_it(self, _):
        return Ref(it=True)

    def ref_description(self, items):
        where = items[-1] if isinstance(items[-1], Where) else Where()
        items = items[:-1] if isinstance(items[-1], Where) else items
        last = items[-1]
        head = last.type in ("NOUN", "GENERIC", "HOOK")
        noun = str(last) if last.type == "NOUN" else ""  # "the tall one": any noun
        shape = "hook" if last.type == "HOOK" else ""
        modifiers = items[:-1] if head else items
        plain = tuple(str(t) for t in modifiers if t.type == "ADJ")
        graded = [GRADED[str(t)] for t in modifiers if t.type == "GRADEDW"]
        if len(graded) > 1:
            raise NotUnderstood("one comparative or superlative at a time, please")
        before = [PLACE_SAID[str(t)] for t in modifiers if t.type == "PLACEW"]
        if before and where.place:
            raise NotUnderstood("one place at a time, please ('the left one on the right'?)")
        if before:
            where = dataclasses.replace(where, place=before[0])
        return where.ref(noun=noun, adjectives=plain, most=graded[0] if graded else "", shape=shape)

    def what_is_where(self, items):  # "what is between object 1 and object 3"
        return Meaning(kind="what_is", ref=items[0].ref())

    def odd_one_out(self, _):
        return Meaning(kind="odd_one_out")

    def which_most(self, items):
        graded = next(t for t in items if t.type == "GRADEDW")
        nouns = [str(t) for t in items if t.type == "NOUN"]
        return Meaning(
            kind="which_most", adjective=GRADED[str(graded)], noun=nouns[0] if nouns else ""
        )

    def effect(self, items):
        ref = next(i for i in items if isinstance(i, Ref))
        done = next((i for i in items if isinstance(i, str) and i in EFFECT_GOALS), "knocked")
        return Meaning(kind="effect", ref=ref, effect=done)

    def happening(self, items):  # an effect that is no move in a direction (OUTCOMES)
        words = tuple(str(t) for t in items)
        if OUTCOMES.get(words) not in EFFECT_GOALS:
            raise NotUnderstood(f"I do not know the effect {' '.join(words)!r}")
        return OUTCOMES[words]

    @staticmethod
    def _tool(items) -> Ref | None:
        return next((i.ref for i in items if isinstance(i, _Tool)), None)

    def tool(self, items):
        return _Tool(items[0])

    def push(self, items):
        ref = items[1]
        way = next((i for i in items if isinstance(i, _Dir)), _Dir(""))
        if way.amount != 1.0:  # "push the ball far left": as far as that, in steps
            return ("moving", ref, (way.way,), (way.amount,), self._tool(items))
        return ("action", PUSH_WAY[way.way], ref, self._tool(items))

    def pull(self, items):
        way = next((i for i in items if isinstance(i, str) and not isinstance(i, Token)), "back")
        if way != "back":  # "pull the cup towards you" says what a pull does anyway
            raise NotUnderstood(f"a pull brings an object towards me: to move it {way}, push it")
        return ("action", "pull", items[1], self._tool(items))

    def from_side(self, items):  # "from the top" / "from above" / "from the side"
        return _Kind("top" if items[-1].type == "ABOVE" else str(items[-1]))

    def grasp(self, items):
        kinds = [str(i) for i in items if isinstance(i, Token) and i.type == "GRASP_KIND"]
        kinds += [i.kind for i in items if isinstance(i, _Kind)]
        if len(set(kinds)) > 1:
            raise NotUnderstood("a grasp is from the top or from the side, not both")
        ref = next(i for i in items if isinstance(i, Ref))
        return ("action", f"{kinds[0]}-grasp" if kinds else "grasp", ref, self._tool(items))

    def dir_word(self, items):
        return DIRECTIONS[str(items[0])]

    def dir_mine(self, items):  # the person's own frame: they face the robot
        return MIRROR[DIRECTIONS[str(items[0])]]

    def dir(self, items):
        way = next(i for i in items if isinstance(i, str) and not isinstance(i, Token))
        amounts = [AMOUNTS[str(t)] for t in items if isinstance(t, Token)]
        if len(amounts) > 1:
            raise NotUnderstood("one amount per direction, please ('a bit left')")
        return _Dir(way, amounts[0] if amounts else 1.0)

    def way_said(self, items):  # a way said without "on" ("left", "to the left")
        return items[0]

    def dir_back(self, _):  # towards the robot: what a pull does
        return "back"

    def dir_away(self, _):  # away from the robot
        return "forward"

    def dirs(self, items):
        return tuple(items)

    @staticmethod
    def _no_amount(action, what: str) -> None:
        if action[0] == "moving":
            raise NotUnderstood(
                f"{what} takes no amount (a push has one strength): ask without 'a bit'"
            )

    def outcome(self, items):
        said = tuple("move" if str(t) == "moves" else str(t) for t in items)
        if said in OUTCOMES:  # "come closer" before "closer" is read as a direction
            return OUTCOMES[said]
        words = tuple(DIRECTIONS.get(w, w) for w in said)
        if words not in OUTCOMES:
            raise NotUnderstood(f"I do not know the effect {' '.join(words)!r}")
        return OUTCOMES[words]

    def what_is(self, items):
        return Meaning(kind="what_is", ref=items[0])

    def compare(self, items):
        first, word, second = (
            i for i in items if isinstance(i, Ref) or getattr(i, "type", "") == "GRADEDW"
        )
        if str(word).endswith("est"):
            raise NotUnderstood(
                f"'{word} than' is not English: say '{COMPARATIVE[GRADED[str(word)]]} than'"
            )
        return Meaning(kind="compare", ref=first, adjective=GRADED[str(word)], other=second)

    def is_adj(self, items):
        return Meaning(kind="is_adj", ref=items[0], adjective=str(items[1]))

    def is_noun(self, items):  # "is object 1 a ball?": a noun asked of an object
        return Meaning(kind="is_adj", ref=items[0], noun=str(items[1]))

    def is_adj_how(self, items):  # "how tall is the box": the robot knows tall, not heights
        return Meaning(kind="is_adj", ref=items[1], adjective=str(items[0]))

    def which(self, items):
        word = str(items[0])
        if word in ADJECTIVES:
            return Meaning(kind="which", adjective=word)
        return Meaning(kind="which", noun=PLURALS.get(word, word))

    def what_happens_if(self, items):  # "would the cup fall over if you pushed it"
        named, action = items[0], items[-1]
        self._no_amount(action, "'what happens if'")
        _, behavior, ref, tool = action
        if not ref.it and ref != named:
            raise NotUnderstood(f"one object at a time, please: say 'it' for {ref_words(named)}")
        return Meaning(kind="what_happens", ref=named, behavior=behavior, tool=tool)

    def compare_or(self, items):  # "which is taller, the box or the cup"
        word, first, second = items
        return self.compare([first, word, second])

    def cancel(self, items):  # what is not to be done, as said (nothing moves)
        said = next((i for i in items if isinstance(i, tuple | Meaning | Ref)), None)
        if isinstance(said, Ref):  # "leave the ball alone"
            return Meaning(kind="cancel", ref=said)
        if isinstance(said, Meaning):  # "don't knock over the cup"
            return Meaning(kind="cancel", ref=said.ref, effect=said.effect)
        if isinstance(said, tuple) and said[0] == "action":
            return Meaning(kind="cancel", ref=said[2], behavior=said[1])
        if isinstance(said, tuple):  # "don't push the ball a bit left": a move not to make
            return Meaning(kind="cancel", ref=said[1])
        return Meaning(kind="cancel")

    def describe(self, items):  # an object in general, or (no reference) every one seen
        ref = next((i for i in items if isinstance(i, Ref)), None)
        return Meaning(kind="describe", ref=ref if ref is not None else Ref(all=True))

    def can_do(self, items):  # what a behavior (or any) would do, to ref or to each in view
        return self._about_doing("can_do", items)

    def history(self, items):  # what it did (to ref, with behavior)
        return self._about_doing("history", items)

    def why(self, items):
        return self._about_doing("why", items)

    def undo(self, _):
        return Meaning(kind="undo")

    def _about_doing(self, kind: str, items) -> Meaning:
        """A clause about a behavior said as an action ("can you push the box", "did you
        pull it") or as a bare verb ("which can you push", "which did you grasp")."""
        ref = next((i for i in items if isinstance(i, Ref)), None)
        action = next((i for i in items if isinstance(i, tuple) and i[0] == "action"), None)
        if action is not None:  # "can you push the box forward": ref and behavior
            return Meaning(kind=kind, ref=action[2], behavior=action[1])
        said = [i for i in items if isinstance(i, str) and not isinstance(i, Token)]
        effect = next((i for i in said if i in OUTCOMES.values()), "")
        tokens = [i for i in items if isinstance(i, Token)]
        verbs = {"PUSH": "push", "PULL": "pull", "GRASPV": "grasp"}
        behavior = next((verbs[t.type] for t in tokens if t.type in verbs), "")
        way = next((i for i in items if isinstance(i, _Dir)), None)
        if behavior == "push" and way is not None:
            behavior = PUSH_WAY[way.way]
        kind_token = next((t for t in tokens if t.type == "GRASP_KIND"), None)
        if behavior == "grasp" and kind_token is not None:
            behavior = f"{kind_token}-grasp"
        return Meaning(kind=kind, ref=ref, behavior=behavior, effect=effect)

    def knock_over(self, _):
        return "knocked"

    def moved(self, items):  # "which can you move left": the effect a move that way is
        way = items[-1].way
        return "pulled" if way == "back" else f"moved-{way}"

    def times(self, items):  # how many times a command is done
        said = next((str(i) for i in items if isinstance(i, Token)), "")
        count = {"once": 1, "twice": 2, **NUMBERS}.get(said)
        if count is None:
            count = int(said) if said.isdigit() else 2  # "a couple of times"
        if not 1 <= count <= 5:
            raise NotUnderstood(f"{count} times is more than I do at once: at most 5")
        return _Times(count)

    def again(self, items):  # the last clause once more (times), with ref for its object
        ref = next((i for i in items if isinstance(i, Ref)), None)
        return Meaning(kind="again", ref=ref, times=self._count(items))

    def clarify(self, items):  # "the cup", after "which do you mean?"
        return Meaning(kind="clarify", ref=next(i for i in items if isinstance(i, Ref)))

    def social(self, _):
        return Meaning(kind="social")

    def bring(self, items):  # "bring the ball closer": what a pull does
        return Meaning(kind="effect", ref=items[0], effect="pulled")

    def what_happens(self, items):
        self._no_amount(items[0], "'what happens if'")
        _, behavior, ref, tool = items[0]
        return Meaning(kind="what_happens", ref=ref, behavior=behavior, tool=tool)

    def how_moves(self, items):
        self._no_amount(items[-1], "'how will it move'")
        named, (_, behavior, ref, tool) = items[0], items[-1]
        if tool is not None:
            raise NotUnderstood(
                "how a tool push moves an object is not learned: ask without the tool"
            )
        if not ref.it and ref != named:
            raise NotUnderstood(
                f"one object at a time, please: 'how will {ref_words(named)} move if I "
                f"{behavior.split('-')[0]} it'"
            )
        return Meaning(kind="how_moves", ref=named, behavior=behavior)

    def which_tool(self, items):  # "what could I use to push the box (left)?"
        action = next(i for i in items if isinstance(i, tuple))
        self._no_amount(action, "'what could I use'")
        _, behavior, ref, tool = action
        if tool is not None:
            raise NotUnderstood("ask which tool to use, or push with the one you name, not both")
        return Meaning(kind="which_tool", ref=ref, behavior=behavior)

    def what_can(self, items):  # how to make ref show an effect
        ref = next(i for i in items if isinstance(i, Ref))
        if any(isinstance(i, Token) and i.type == "GRASPV" for i in items):  # "to grasp the cup"
            return Meaning(kind="what_can", ref=ref, effect="grasped")
        way = next((i for i in items if isinstance(i, _Dir)), None)  # "to move the ball right"
        if way is not None:
            if way.amount != 1.0:
                raise NotUnderstood("'how can I' takes no amount: ask without 'a bit'")
            return Meaning(kind="what_can", ref=ref, effect=self.moved([way]))
        effect = next(i for i in items if isinstance(i, str) and not isinstance(i, Token))
        return Meaning(kind="what_can", ref=ref, effect=effect)

    @staticmethod
    def _count(items) -> int:
        return next((i.count for i in items if isinstance(i, _Times)), 1)

    def act_using(self, items):  # "use the thin cylinder to push the box left"
        tool, action = items[0], items[1]
        if action[-1] is not None:
            raise NotUnderstood("one object to push with at a time, please")
        return self.act([(*action[:-1], tool), *items[2:]])

    def act(self, items):
        count = self._count(items)
        if items[0][0] == "moving":
            _, ref, ways, amounts, tool = items[0]
            return Meaning(kind="move", ref=ref, directions=ways * count, amounts=amounts * count,
                           tool=tool)  # fmt: skip
        _, behavior, ref, tool = items[0]
        return Meaning(kind="act", ref=ref, behavior=behavior, tool=tool, times=count)

    def move(self, items):  # "move it left twice": the directions repeated
        ways = items[1] * self._count(items)
        amounts = tuple(w.amount for w in ways)
        return Meaning(
            kind="move",
            ref=items[0],
            directions=tuple(w.way for w in ways),
            amounts=() if all(a == 1.0 for a in amounts) else amounts,
            tool=self._tool(items),
        )

    def start(self, items):
        return list(items)
