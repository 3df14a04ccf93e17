"""The robot's words (bus-free): the nouns' plurals, the adjectives and their graded forms,
the directions, the effect words, the words a sentence may hold around them, and what a
text is made of before it is parsed (``normalise``, ``unknown_words``). The grammar over
them is ``services.language.grammar``."""

from __future__ import annotations

import re

from core.vocabulary import NOUNS

PLURALS = {"balls": "ball", "boxes": "box", "cups": "cup", "cylinders": "cylinder"}
ADJECTIVES = ("edgy", "round", "short", "tall", "thin", "thick")
#: comparatives and superlatives -> the adjective they grade ("the taller one", "the tallest")
GRADED = {"edgier": "edgy", "edgiest": "edgy", "rounder": "round", "roundest": "round",
          "shorter": "short", "shortest": "short", "taller": "tall", "tallest": "tall",
          "thinner": "thin", "thinnest": "thin", "thicker": "thick",
          "thickest": "thick"}  # fmt: skip
SUPERLATIVE = {a: w for w, a in GRADED.items() if w.endswith("est")}
COMPARATIVE = {a: w for w, a in GRADED.items() if w.endswith("er")}
DIRECTIONS = {"left": "left", "right": "right", "forward": "forward", "back": "back",
              "backward": "back", "backwards": "back", "closer": "back"}  # fmt: skip
#: the person's frame to the robot's: they stand across the table, facing it
MIRROR = {"left": "right", "right": "left", "forward": "back", "back": "forward"}
#: rough amounts, as multiples of a move's step (``terms.STEP``)
AMOUNTS = {"a bit": 0.5, "a little": 0.5, "a little bit": 0.5, "slightly": 0.5, "far": 1.5,
           "a lot": 1.5}  # fmt: skip
#: effect words of "what can I do to make X ..." -> effect label
OUTCOMES = {
    ("move", "left"): "moved-left", ("move", "right"): "moved-right",
    ("move", "forward"): "moved-forward", ("move", "away"): "moved-forward",
    ("move", "back"): "pulled",
    ("come", "closer"): "pulled", ("fall", "over"): "knocked", ("fall",): "knocked",
    ("disappear",): "disappeared", ("be", "grasped"): "grasped",
}  # fmt: skip
FILLER = ("the", "a", "an", "please", "can", "could", "would", "should", "must", "will",
          "you", "i", "we", "me", "do", "to", "make", "if", "when", "whether", "what", "whats",
          "how", "tell", "is", "are", "which", "objects", "ones", "things", "thing", "one",
          "happens", "happen", "object", "number", "kind", "sort", "type", "of", "or", "not",
          "it", "then", "and", "after", "that", "next", "up", "top", "side", "be", "come",
          "fall", "over", "disappear", "grasped", "move", "moves", "push", "pushed", "pushes",
          "pull", "pulled", "pulls", "grasp", "grab", "grabbed", "pick", "picked", "towards",
          "toward", "away", "from", "knock", "knocked", "topple", "tip", "my", "your", "on",
          "bit", "little", "slightly", "far", "lot")  # fmt: skip


def vocabulary() -> dict[str, list[str]]:
    """The words the robot knows, by kind (what an unknown-word answer lists)."""
    return {
        "nouns": list(NOUNS),
        "adjectives": list(ADJECTIVES),
        "verbs": ["push", "pull", "grasp", "top grasp", "side grasp", "move"],
        "directions": sorted(set(DIRECTIONS)),
        "effects": sorted({" ".join(k) for k in OUTCOMES}),
        "references": ["object N", "it", "the ADJECTIVE NOUN", "the tallest / taller NOUN",
                       "the left / nearest / middle one", "the NOUN on the left / on my right",
                       "the NOUN next to / behind / in front of ...", "between ... and ..."],
        "questions": ["what is", "is ... ADJECTIVE", "is ... taller than ...", "which objects are",
                      "which is the tallest",
                      "which is the odd one out", "what happens if i", "how will ... move if i",
                      "what can i do to make", "tell me about", "which objects can you",
                      "can you ...?", "what do you see"],
        "commands": ["push / pull / grasp ...", "move ... DIRECTION", "knock over ...",
                     "push ... with ...", "move ... DIRECTION with ...",
                     "make ... fall over / disappear / come closer / be grasped",
                     "... twice / N times", "do that again", "don't ...", "stop",
                     "pull ... with the hook", "undo that", "what could I use to push ..."],
        "memory": ["what did you do (to ...)", "did you push ...", "why did you ..."],
    }  # fmt: skip


FORM_WORDS = ("odd", "out", "does", "doesnt", "belong", "than", "with", "using", "show", "any",
              "them", "there", "fit", "in", "others", "rest", "fast", "roll", "rolls", "go",
              "should", "needs", "further", "bring", "want", "need", "like", "lets", "ahead",
              "try", "mind", "about", "wonder", "know", "same", "this", "above", "pushing",
              "pulling", "grasping", "grabbing", "take", "takes", "took", "taking", "picking",
              "all", "dont", "stop", "moving", "never", "forget", "cancel", "no", "hold",
              "wait", "leave", "alone", "actually", "hello", "hi", "thank", "thanks", "good",
              "job", "done", "describe", "everything", "more", "say", "something", "think",
              "look", "talk", "see", "table", "for", "able", "possible", "anything", "here",
              "do", "once", "twice", "times", "two", "three", "four", "five", "couple",
              "again", "repeat", "time", "mean", "meant", "use", "tool", "hook", "called",
              "suppose", "imagine", "effect", "result", "touch", "nevermind", "these",
              "those", "possibly", "may", "might", "morning", "afternoon", "evening", "bye",
              "goodbye", "doing", "instead", "get", "best", "way", "give", "description",
              "properties", "features", "maybe", "perhaps", "nice", "great", "toppled",
              "tipped", "slide", "slides")  # fmt: skip
#: where an object is ("the left one", "the ball next to the box"; ``transform.PLACE_SAID``)
PLACE_WORDS = ("leftmost", "rightmost", "nearest", "closest", "nearer", "near", "farthest",
               "furthest", "middle", "centre", "center", "at", "beside", "by", "close",
               "between", "behind", "front", "stands")  # fmt: skip
#: what the robot did ("what did you do to the ball?", "why did you ...", "undo that")
MEMORY_WORDS = ("did", "was", "last", "why", "undo", "where", "have", "happened", "many",
                "put")  # fmt: skip
KNOWN = (
    set(NOUNS) | set(PLURALS) | set(ADJECTIVES) | set(GRADED) | set(DIRECTIONS) | set(FILLER)
    | set(FORM_WORDS) | set(PLACE_WORDS) | set(MEMORY_WORDS) | {"happens"}
)  # fmt: skip
EFFECT_GOALS = ("knocked", "disappeared", "grasped", "pulled")  # what "make X ..." can ask for


def normalise(text: str) -> str:
    text = text.lower().replace("-", " ").replace("\u2019", "'").replace("what's", "whats")
    text = text.replace("doesn't", "doesnt").replace("don't", "dont")
    text = re.sub(r"\bi'd\b", "i would", text)
    text = re.sub(r"\blet's\b", "lets", text)
    text = re.sub(r"[?!.,;:]", " ", text)
    return " ".join(text.split())


def unknown_words(text: str) -> list[str]:
    return [w for w in normalise(text).split() if w not in KNOWN and not w.isdigit()]
