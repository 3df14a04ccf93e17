"""The contract's closed word lists, each as a tuple and as the ``Literal`` its fields are
typed by: the behaviors, the effects, the nouns, the adjectives and their pairs, the adverbs,
the kinds of a clause. A request and a reply that carry one of these words share its type,
so a client decoding a reply learns a misspelt word as early as a service decoding a
request (``tests/unit/test_contract_words.py`` walks every Struct of the contract for it)."""

from __future__ import annotations

from typing import Literal

from core import motion, vocabulary

BEHAVIORS = ("top-grasp", "side-grasp", "push-left", "push-right", "push-forward", "pull")
EFFECTS = (
    "moved-left", "moved-right", "moved-forward", "pulled", "grasped", "knocked",
    "disappeared", "no-change",
)  # fmt: skip
#: Pushes made with a held object and a pull with a held hook (thesis 5.1; ``sim.tool``,
#: ``sim.hook``): the same effect labels, a predictor of their own beside the six (a test
#: keeps the names equal to ``sim.tool.TOOL_BEHAVIORS``).
TOOL_BEHAVIORS = ("tool-push-left", "tool-push-right", "tool-push-forward", "tool-pull")
#: The nouns of thesis 3.2 and the adjective pairs of 3.4.2 (``core.vocabulary``).
NOUNS = vocabulary.NOUNS
PAIRS = vocabulary.PAIRS
ADJECTIVES = tuple(vocabulary.PAIR_OF)
#: The adverb pairs of thesis 5.1 (``core.motion``) and their words.
ADVERB_PAIRS = motion.PAIRS
ADVERBS = tuple(w for p in motion.PAIRS for w in motion.WORDS[p])
#: Every kind of clause the language's grammar gives (``language.Meaning.kind``).
KINDS = (
    "what_is", "is_adj", "which", "which_most", "compare", "odd_one_out", "what_happens",
    "how_moves", "what_can", "act", "move", "effect", "cancel", "social",
    "describe", "can_do", "again", "clarify", "history", "why", "undo", "which_tool",
)  # fmt: skip

Behavior = Literal[BEHAVIORS]
ToolBehavior = Literal[TOOL_BEHAVIORS]
#: What an interaction's behavior may be: the six of the hand, or a tool push.
AnyBehavior = Literal[BEHAVIORS + TOOL_BEHAVIORS]
#: The behaviors that move an object (``core.motion.MOVING``): the adverbs' behaviors.
MovingBehavior = Literal[motion.MOVING]
Effect = Literal[EFFECTS]
Noun = Literal[NOUNS]
Pair = Literal[PAIRS]
Adjective = Literal[ADJECTIVES]
AdverbPair = Literal[ADVERB_PAIRS]
Adverb = Literal[ADVERBS]
Kind = Literal[KINDS]
#: No word: a reply's field where there is none to give (not learned, nothing done).
NoWord = Literal[""]
