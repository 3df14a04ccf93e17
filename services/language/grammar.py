"""The robot's English: a grammar (lark, Earley) over its learned vocabulary -> meanings.

Vocabulary: the nouns and adjectives it learned (thesis 3.4.2-3.4.3), its behaviors
(push, pull, grasp), the effect words (move left/right/forward, come closer, fall over,
disappear, be grasped), references ("object 2", "it", "the tall box"), and "then"; the
word lists and the text's clean-up are ``services.language.lexicon``'s.

Forms (case and punctuation ignored; clauses joined by "then", "and", "and then", "after
that", "next"), each with the paraphrases the grammar takes over the same vocabulary
(``tests/unit/test_language.py`` holds five or more per form):

    what is object 2 / what's it / tell me what the tall box is / what kind of object is it
    is the cylinder tall / is object 2 tall or not / tell me whether it is tall
    which objects are round / which ones are round / what objects are boxes
    what happens if i push the ball left / what would happen if you pushed it to the left
    what can i do to make the box move forward / how can i make it move away
    push the tall box left / could you push the tall one to the left please / pull it
    grasp the thin cylinder / top grasp object 1 / pick up the ball
    move the cup left then forward / make it move to the left and after that away
    which box is the tallest / which one is the roundest / tell me which is the thinnest
    knock over the tall box / make it fall over / make the cup disappear / topple it
    which is the odd one out / what's the odd one out / which doesn't belong
    is the box taller than the cup / tell me whether object 1 is thinner than object 2
    how will the ball move if i push it left / how would object 2 move when you pull it
    push the box left with the thin cylinder / push it using object 3 / move the ball
    right with the tall box / what happens if i push the ball left with object 2

References grade an adjective as well: "the tallest box", "the rounder one", "the
shortest" pick, among the objects that fit the rest of the description, the one the
adjective model calls most so (a near tie is asked back).

Directions: left, right, forward, back (backward, closer), "to the left", "towards the
right", "away (from you)" = forward, "towards you" / "closer to you" = back: the robot's
own frame ("your left" too). Said from where the person stands, across the table facing
the robot: "my left" / "to my left" = the robot's right, "my right" its left, "towards
me" / "closer to me" = forward, "away from me" = back. Amounts: "a bit", "a little",
"slightly" (half a step), "far", "a lot" (one and a half): "move the cup a bit left",
"push the ball far to my right" (a push with an amount is a move: the planner's steps).
"the tall one / thing / object" refers by adjectives alone. Verbs also in the past and
third person (pushed, pulls, grabbed, picked up).
An instrument ("with the thin cylinder", "using object 3": thesis 5.1's tool sentences)
goes with a push and a move; a pull or a grasp with one parses and is refused (a straight
tool has no hook, a tool held cannot grasp).

``parse`` returns the clauses as ``Meaning`` objects, or raises ``UnknownWords`` (naming
them and the known words) or ``NotUnderstood`` (words all known, sentence not a form).
"""

from __future__ import annotations

import dataclasses

from lark import Lark, Token, Transformer, exceptions

from core.vocabulary import NOUNS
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
    normalise,
    unknown_words,
)
from services.language.meaning import KINDS, Meaning, Ref, ref_words  # noqa: F401


def _alternatives(words) -> str:
    return " | ".join(f'"{w}"' for w in sorted(words, key=len, reverse=True))


GRAMMAR = rf"""
start: clause (_then clause)*
?clause: what_is | is_adj | compare | which | which_most | odd_one_out | what_happens
       | how_moves | what_can | act | move | effect

what_is: _what ("is" | "are") ref
       | "whats" ref
       | _ask? "tell" "me" _what ref ("is" | "are")
       | _what ("kind" | "sort" | "type") "of" ("object" | "thing") ("is" | "are") ref
is_adj: ("is" | "are") ref ADJ ("or" "not")?
      | _ask? "tell" "me" ("if" | "whether") ref ("is" | "are") ADJ
      | ref ("is" | "are") ADJ
compare: ("is" | "are") ref GRADEDW "than" ref
       | _ask? "tell" "me" ("if" | "whether") ref ("is" | "are") GRADEDW "than" ref
which: ("which" | "what") _set? ("are" | "is") ("the"? ADJ _set? | PLURAL)
which_most: (_ask? "tell" "me")? ("which" | "what") (_one | NOUN)? "is" "the" GRADEDW _head?
_head: NOUN | GENERIC
odd_one_out: (_ask? "tell" "me")? ("which" | "what") _one? "is" "the" _odd
           | "whats" "the" _odd
           | ("which" | "what") _one? ("does" "not" | "doesnt") "belong"
what_happens: _what ("happens" | "will" "happen" | "would" "happen") ("if" | "when") _subj action
how_moves: "how" ("does" | "will" | "would") ref ("move" | "moves") ("if" | "when") _subj action
what_can: _what ("can" | "should" | "must") "i" "do" "to" ("make" ref outcome | GRASPV ref)
        | "how" ("can" | "do" | "should") "i" ("make" ref outcome | GRASPV ref)
act: _ask? action "please"?
move: _ask? ("move" ref dirs | "make" ref "move" dirs) tool? "please"?
effect: _ask? "make" ref happening "please"?
      | _ask? ("knock" | "topple" | "tip") ref "over"? "please"?
      | _ask? ("knock" | "tip") "over" ref "please"? -> effect
happening: HAPPENWORD+

_what: "what"
_odd: "odd" ("one" | "object" | "thing") "out"
_set: "objects" | "ones" | "things" | "of" "the" ("objects" | "things")
_one: "object" | "one" | "thing" | "of" "the" ("objects" | "things" | "ones")
_subj: "i" | "you" | "we"
_ask: "please" | ("can" | "could" | "would") "you" "please"?
_then: "then" | "and" "then" | "and" | "after" "that" | "and" "after" "that" | "next"

action: PUSH ref dir? tool? -> push
      | PUSH ref tool dir -> push
      | PULL ref tool? -> pull
      | GRASP_KIND? GRASPV ref tool? -> grasp
tool: ("with" | "using") ref
dirs: dir (_then? dir)*
dir: AMOUNT? way AMOUNT?
way: DIR -> dir_word
   | ("to" | "towards" | "toward" | "on") "the" DIR -> dir_word
   | ("to" | "towards" | "toward" | "on")? "your" DIR -> dir_word
   | ("to" | "towards" | "toward" | "on")? "my" DIR -> dir_mine
   | ("towards" | "toward") "you" -> dir_back
   | "closer" "to" "you" -> dir_back
   | "away" ("from" "you")? -> dir_away
   | ("towards" | "toward") "me" -> dir_away
   | "closer" "to" "me" -> dir_away
   | "away" "from" "me" -> dir_back
outcome: OUTWORD+

ref: "the"? "object" "number"? INT -> ref_number
   | "it" -> ref_it
   | ("the" | "a" | "an") (ADJ | GRADEDW)* (NOUN | GENERIC) -> ref_description
   | "the" GRADEDW -> ref_description

PUSH: "push" | "pushed" | "pushes"
PULL: "pull" | "pulled" | "pulls"
GRASPV: "grasp" | "grasped" | "grab" | "grabbed" | "pick" " up" | "picked" " up"
GRASP_KIND: "top" | "side"
GENERIC: "thing" | "one" | "object"
NOUN: {_alternatives(NOUNS)}
PLURAL: {_alternatives(PLURALS)}
ADJ: {_alternatives(ADJECTIVES)}
GRADEDW: {_alternatives(GRADED)}
DIR: {_alternatives(DIRECTIONS)}
AMOUNT: {
    " | ".join(
        " ".join(f'"{w}"' if i == 0 else f'" {w}"' for i, w in enumerate(a.split()))
        for a in sorted(AMOUNTS, key=len, reverse=True)
    )
}
HAPPENWORD: "fall" | "over" | "disappear" | "be" | "grasped" | "come" | "closer"
OUTWORD: "move" | "moves" | "come" | "fall" | "over" | "disappear" | "be" | "grasped" | "away"
       | DIR

%import common.INT
%import common.WS
%ignore WS
"""


@dataclasses.dataclass(frozen=True)
class _Dir:
    """A direction in the robot's frame and how far ("a bit": 0.5 of a step) while parsed."""

    way: str
    amount: float = 1.0


@dataclasses.dataclass(frozen=True)
class _Tool:
    """The instrument of a clause while it is parsed ("with the thin cylinder")."""

    ref: Ref


class UnknownWords(ValueError):
    def __init__(self, words: list[str]):
        self.words = words
        super().__init__(f"unknown words: {words}")


class NotUnderstood(ValueError):
    """Every word is known but the sentence is none of the forms."""


class _ToMeaning(Transformer):
    def ref_number(self, items):
        return Ref(number=int(items[0]))

    def ref_it(self, _):
        return Ref(it=True)

    def ref_description(self, items):
        last = items[-1]
        head = last.type in ("NOUN", "GENERIC")
        noun = str(last) if last.type == "NOUN" else ""  # "the tall one": any noun
        modifiers = items[:-1] if head else items
        plain = tuple(str(t) for t in modifiers if t.type == "ADJ")
        graded = [GRADED[str(t)] for t in modifiers if t.type == "GRADEDW"]
        if len(graded) > 1:
            raise NotUnderstood("one comparative or superlative at a time, please")
        return Ref(noun=noun, adjectives=plain, most=graded[0] if graded else "")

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
        behavior = {"left": "push-left", "right": "push-right", "forward": "push-forward",
                    "back": "pull", "": "push"}[way.way]  # fmt: skip
        return ("action", behavior, ref, self._tool(items))

    def pull(self, items):
        return ("action", "pull", items[1], self._tool(items))

    def grasp(self, items):
        kind = (
            str(items[0]) if isinstance(items[0], Token) and items[0].type == "GRASP_KIND" else ""
        )
        ref = next(i for i in items if isinstance(i, Ref))
        return ("action", f"{kind}-grasp" if kind else "grasp", ref, self._tool(items))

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
        words = tuple(DIRECTIONS.get(str(t), str(t)) for t in items)
        words = tuple("move" if w == "moves" else w for w in words)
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

    def which(self, items):
        word = str(items[0])
        if word in ADJECTIVES:
            return Meaning(kind="which", adjective=word)
        return Meaning(kind="which", noun=PLURALS.get(word, word))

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

    def what_can(self, items):
        if isinstance(items[0], Token):  # "to grasp the cup"
            return Meaning(kind="what_can", ref=items[1], effect="grasped")
        return Meaning(kind="what_can", ref=items[0], effect=items[1])

    def act(self, items):
        if items[0][0] == "moving":
            _, ref, ways, amounts, tool = items[0]
            return Meaning(kind="move", ref=ref, directions=ways, amounts=amounts, tool=tool)
        _, behavior, ref, tool = items[0]
        return Meaning(kind="act", ref=ref, behavior=behavior, tool=tool)

    def move(self, items):
        ways = items[1]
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


_PARSER = Lark(GRAMMAR, parser="earley", lexer="dynamic")


def parse(text: str) -> list[Meaning]:
    """The clauses of ``text`` (see the module docstring)."""
    unknown = unknown_words(text)
    if unknown:
        raise UnknownWords(unknown)
    clean = normalise(text)
    if not clean:
        raise NotUnderstood("say something: a question or a command")
    try:
        tree = _PARSER.parse(clean)
    except exceptions.LarkError as exc:
        raise NotUnderstood(f"I know every word of {clean!r} but not the sentence") from exc
    try:
        return _ToMeaning().transform(tree)
    except exceptions.VisitError as exc:
        if isinstance(exc.orig_exc, NotUnderstood):
            raise exc.orig_exc from None
        raise
