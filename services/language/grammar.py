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
goes with a push, a pull and a move; "the hook" is what perception sees as one (no learned
noun: ``core.tool_relations.hooked``); a grasp with one parses and is refused (a tool held
cannot grasp), and the simulator refuses a pull with a straight tool by name.

Grown on the development half of the corpus (``services.language.corpus``, issue 43): "what
if i push it left", "if you push the cup left what will happen", "would the cup fall over
if you pushed it", "which is taller, the box or the cup", "show me the round ones", "are
there any cups", "which one does not fit in", requests ("i want you to", "you should",
"lets", "would you mind", "how about", "try" with a verb in -ing), "the box needs to go
right", "bring the ball closer", "grab the cup from above", "that (one)", "the same one".

Places (``where``; resolved by ``places`` from where perception sees each object): "the
left one", "the leftmost box", "the far ball", "the object on the right", "the one on my
left" (the person's: the robot's right), "the one nearest to you" / "nearest to me", "the
one in the middle", "the ball next to the box", "the object beside the cup", "the box
behind the ball", "the object in front of the cup", "the one to the left of the ball",
"what is between object 1 and object 3". After a push, "on the left" is the push's
direction ("push the box on the left" pushes it left); "the box that is on the left"
names it by place. The robot's memory (``history``): "what did you (just) do", "what was
the last thing you did", "what did you do to the ball", "which objects did you push", "did
you pull object 2", "where did the ball go", "why did you push the box left", "undo that",
"undo the last move", "take that back".

Grown on 2026-12-25 on the second set's development half and the first set's read held-out
half: the forms listed in the service's README ("is object 1 a ball", "how tall is the
box", "push ball left", "never mind, push the box instead", "put it back", ...). A sentence
none of whose misspelling readings parses names those words as unknown ("how old are you").

The text is read first (``services.language.spelling``: fillers, synonyms, misspellings).
``parse`` returns the clauses as ``Meaning`` objects (``understand``: with that reading), or
raises ``UnknownWords`` (naming them) or ``NotUnderstood`` (words all known, sentence not
a form).
"""

from __future__ import annotations

import re

from lark import Lark, exceptions

from core.vocabulary import NOUNS
from services.language.lexicon import (
    ADJECTIVES,
    AMOUNTS,
    DIRECTIONS,
    GRADED,
    PLURALS,
    unknown_words,
)
from services.language.meaning import (  # noqa: F401  (grammar.Meaning, grammar.NotUnderstood, ...)
    KINDS,
    Meaning,
    NotUnderstood,
    Ref,
    UnknownWords,
    ref_words,
)
from services.language.spelling import Reading, readings
from services.language.transform import ToMeaning


def _alternatives(words) -> str:
    return " | ".join(f'"{w}"' for w in sorted(words, key=len, reverse=True))


GRAMMAR = rf"""
start: clause (_then clause)*
     | cancel clause (_then clause)*
?clause: what_is | is_adj | compare | which | which_most | odd_one_out | what_happens
       | how_moves | what_can | act | move | effect | cancel | social | describe
       | can_do | again | clarify | history | why | undo | which_tool

what_is: _what ("is" | "are") ref
       | _what ("is" | "are") where -> what_is_where
       | ("which" | "what") _one ("is" | "are") where -> what_is_where
       | "whats" ref
       | _ask? _tellme _what ref ("is" | "are")
       | _what ("kind" | "sort" | "type") "of" ("object" | "thing") ("is" | "are") ref
       | (_what ("is" | "are") | "whats") ref "called"
is_adj: ("is" | "are") ref ADJ ("or" "not")?
      | ("is" | "are") ref ("a" | "an") NOUN -> is_noun
      | "how" ADJ ("is" | "are") ref -> is_adj_how
      | _ask? _tell ("if" | "whether") ref ("is" | "are") ADJ
      | ref ("is" | "are") ADJ
      | ("would" | "do") "you" ("say" | "think") "that"? ref ("is" | "are") ADJ
compare: ("is" | "are") ref GRADEDW "than" ref
       | _ask? _tell ("if" | "whether") ref ("is" | "are") GRADEDW "than" ref
       | ("which" | "what") _one? ("is" | "are") GRADEDW ref "or" ref -> compare_or
which: ("which" | "what") _set? ("are" | "is") ("the"? ADJ _set? | PLURAL)
     | "show" "me" ("all"? "the" (ADJ _set | PLURAL))
     | ("are" | "is") ("any" ("of" "them")? | "there" "any") (ADJ _set? | PLURAL)
which_most: (_ask? _tell)? ("which" | "what") (_one | NOUN)? "is" "the" GRADEDW _head?
_head: NOUN | GENERIC
odd_one_out: (_ask? _tell)? ("which" | "what") _one? "is" "the" _odd
           | "whats" "the" _odd
           | ("which" | "what") _one? ("does" "not" | "doesnt") _fit
what_happens: _tellme? _what _happens _if _subj action
            | _what "if" _subj action
            | _if _subj action _what _happens
            | _aux ref _guess _if _subj action -> what_happens_if
            | "do" "you" "think" "that"? ref _aux _guess _if _subj action -> what_happens_if
            | _what _aux ref "do" _if _subj action -> what_happens_if
            | ("suppose" | "imagine") _subj action _what _happens
            | (_what ("is" | "are") | "whats") "the" ("effect" | "result") "of" action
            | "and" _if _subj action
_if: "if" | "when"
_guess: (OUTWORD | "roll" | "rolls" | "slide" | "slides" | "tip" | "go")+
_aux: "will" | "would" | "does"
_happens: "happens" | "will" "happen" | "would" "happen"
_fit: "belong" | "fit" ("in" | "with" "the" ("others" | "rest"))?
how_moves: "how" ("fast" | "far")? _aux ref _moves _if _subj action
_moves: "move" | "moves" | "roll" | "rolls" | "go"
what_can: _what (("can" | "should" | "must") "i" | "do" "i" "have" "to") "do" "to" _goal
        | "how" ("can" | "could" | "do" | "should") _subj _goal
        | (_what "is" | "whats") "the" "best" "way" "to" _goal
_goal: "make" ref outcome | "get" ref "to" outcome | GRASPV ref | knock_over ref
     | ("knock" | "tip") ref "over" | "move" ref dir
act: _ask? action times? "instead"? "please"?
   | "can" "you" action times? "please"
   | "why" "dont" "you" action times?
   | _ask? "use" ref "to" action times? "please"? -> act_using
   | "with" ref action times? "please"? -> act_using
times: COUNTWORD | (INT | NUMBER) "more"? "times" | "a" "couple" "of" "times"
COUNTWORD: "once" | "twice"
NUMBER: "two" | "three" | "four" | "five"
move: _ask? ("move" ref dirs | "make" ref ("move" | "go") dirs) tool? times? "please"?
    | ref ("should" | "needs" "to" | "must") ("go" | "move" | "be" "further"?) dirs
    | "i" ("need" | "want") ref dirs
effect: _ask? "make" ref happening "please"?
      | "can" "you" "make" ref happening "please"
      | _ask? _knock ref "over"? "please"?
      | _ask? ("knock" | "knocked" | "tip" | "tipped") "over" ref "please"? -> effect
      | _ask? "bring" ref ("closer" ("to" "you")? | ("towards" | "toward") "you") "please"? -> bring
happening: HAPPENWORD+
_knock: "knock" | "knocked" | "topple" | "toppled" | "tip" | "tipped"
cancel: ("no" | "wait")? _cancel
_cancel: _neg (action | effect | "do" ("that" | "it") | ("touch" | "move") ref)
      | "stop" ("it" | "that" | "moving")? | "never" "mind" "that"? | "nevermind"
      | "forget" ("it" | "that" | "about" ("it" | "that"))
      | "cancel" ("that" | "it")? | "no" ("dont" | "wait")? | "hold" "on" | "wait"
      | "leave" ref "alone"
_neg: "please"? "actually"? ("dont" | "do" "not" | "never")
describe: "describe" (ref | _all) ("for" "me")? "please"?
        | _ask? _tell ("more"? "about" | "everything" "about") (ref | _all)
        | _what "can" "you" ("tell" "me" | "say") "about" ref
        | _what "do" "you" ("know" "about" | "think" "of") ref
        | "give" "me" "a" "description" "of" ref
        | (_what ("is" | "are") | "whats") "the" ("properties" | "features") "of" ref
        | (_what ("is" | "are") | "whats") ref "like"
        | _what "does" ref "look" "like"
        | ("say" "something" | "talk") "about" ref
        | _what ("do" "you" "see" | ("is" | "objects" "are") _on_table)
        | "whats" _on_table
        | _what ("objects" | "things") ("are" "there" | ("can" | "do") "you" "see") _on_table?
        | _what "can" "you" "see" _on_table?
_all: "all" "the" ("objects" | "things") | "the" ("objects" | "things") _on_table? | "everything"
_on_table: "on" "the" "table"
can_do: _able action ("or" "not")?
      | _able (knock_over ref | ("knock" | "tip") ref "over" | "make" ref (happening | outcome))
      | ("can" | "could") ref "be" _done
      | _what ("can" | "could") "you" "do" "with" ref
      | _what "are" "you" "able" "to" "do" ("with" ref)?
      | _what "can" "you" "do"
      | ("which" | "what") _who? ("can" | "could") "you" _bare
      | ("which" | "what") _who? _aux outcome _if "you" _bare "them" dir?
      | "is" "there" "anything" "you" "can" _bare
      | "can" "anything" "here"? "be" _done
_able: "can" "you" | "are" "you" "able" "to" | "is" "it" "possible" "to"
_who: _set | "of" "them"
_bare: PUSH dir? | PULL | GRASP_KIND? GRASPV | knock_over | "make" (happening | outcome)
     | moved
moved: "move" dir
_done: PUSH dir? | PULL | GRASPV | knock_over
knock_over: ("knock" | "knocked" | "tip") "over" | "topple"
again: _redo ("again" | "once" "more")? times? "please"?
     | "once"? "again" "please"? | "one" "more" "time" | "the"? "same" "again"? "with" ref
     | "what" "about" ref | "and" ref
_redo: "do" ("that" | "it") | "repeat" ("that" | "it")?
clarify: ("i" ("mean" | "meant"))? ref "please"?
       | "that" "one" ref
which_tool: _what _may _subj "use" "to" action
          | ("which" | "what") _tool_word _may _subj ("use" "to" action | action "with")
          | "with" ("which" | "what") _tool_word? _may _subj action
_may: "could" | "can" | "should" | "would"
_tool_word: "object" | "tool" | "thing" | "one"
history: _what ("did" "you" "do" | "have" "you" "done") (("to" | "with") ref)?
       | _tell _what "you" ("did" | "have" "done") (("to" | "with") ref)?
       | _what "happened" "to" ref
       | _what "was" "the" "last" _one "you" "did"
       | _what "did" "you" "last" "do"
       | "how" "did" ref ("move" | "go") (_if "you" _bare "it")?
       | "how" "many" "times" "did" "you" action
       | ("which" | "what") _set? ("did" | "have") "you" _bare "last"?
       | ("did" | "have") "you" action
       | ("where" | "how" "far") "did" ref ("go" | "move")
why: "why" "did" "you" (action | "do" ("that" | "it")) | "why"
undo: (("can" | "could" | "would") "you" "please"?)? _undo "please"?
_undo: "undo" ("that" | "it" | "the" "last" ("move" | _one))? | "take" ("that" | "it") "back"
     | "put" ("it" | "that") "back" ("where" "it" "was")?
     | "move" ("it" | "that") "back" "to"? "where" "it" "was"
social: ("hello" | "hi" "there"? | "thank" "you" | "thanks" | "good" "job") "done"?
      | "thanks" "a" "lot" | "good" ("morning" | "afternoon" | "evening")
      | "how" "are" "you" "doing"? | "bye" | "goodbye"

_what: "what"
_odd: "odd" ("one" | "object" | "thing") "out"
_set: "objects" | "ones" | "things" | "of" "the" ("objects" | "things") | "of" ("these" | "those")
_one: "object" | "one" | "thing" | "of" "the" ("objects" | "things" | "ones")
    | "of" ("these" | "those")
_subj: "i" | "you" | "we"
_ask: "please" | "can" "you" "please" | ("could" | "would") "you" ("please" | "possibly")?
    | "please" ("could" | "would" | "can") "you"
    | "you" ("should" | "could" | "can" | "must" | "may" | "might")
    | "i" ("want" | "need") "you" "to"
    | "i" "would" "like" "you" "to" | "lets" | "go" "ahead" "and" | "try" "to"?
    | "would" "you" "mind" | "how" "about" | "maybe" | "perhaps"
    | "it" "would" "be" ("nice" | "great" | "good") "if" "you"
_tell: ("can" "you")? "tell" "me"
_tellme: _tell | "i" "wonder" | "i" "would" "like" "to" "know" | "do" "you" "know"
_then: "then" | "and" "then" | "and" | "after" "that" | "and" "after" "that" | "next"

action: PUSH ref dir? tool? -> push
      | PUSH ref tool dir -> push
      | PULL ref way_off? tool? -> pull
      | GRASP_KIND? GRASPV ref from_side? tool? -> grasp
from_side: "from" ("the" GRASP_KIND | ABOVE)
tool: ("with" | "using") ref
dirs: dir (_then? dir)*
dir: AMOUNT? way AMOUNT?
way: way_off -> way_said
   | "on" "the" DIR -> dir_word
   | "on" "your" DIR -> dir_word
   | "on" "my" DIR -> dir_mine
way_off: DIR -> dir_word
   | ("to" | "towards" | "toward") "the" DIR -> dir_word
   | ("to" | "towards" | "toward")? "your" DIR -> dir_word
   | ("to" | "towards" | "toward")? "my" DIR -> dir_mine
   | ("towards" | "toward") "you" -> dir_back
   | "closer" "to" "you" -> dir_back
   | "away" ("from" "you")? -> dir_away
   | ("towards" | "toward") "me" -> dir_away
   | "closer" "to" "me" -> dir_away
   | "away" "from" "me" -> dir_back
outcome: OUTWORD+

ref: "the"? "object" "number"? (INT | NUMBER) -> ref_number
   | "the"? "object" "number"? "one" -> ref_one
   | "number" (INT | NUMBER | "one") -> ref_number
   | ("it" | "that" "one"? | "this" "one"? | "the" "same" "one") -> ref_it
   | ("the" | "a" | "an") PLACEW? (ADJ | GRADEDW)* (NOUN | GENERIC | HOOK) where? -> ref_description
   | "the" GRADEDW -> ref_description
   | (ADJ | GRADEDW)* NOUN where? -> ref_description
where: ("that" ("is" | "stands"))? (side | from_me | middle | next_to | between | of_side)
side: ("on" | "at") ("the" | "your") SIDE | ("on" | "at" | "to") "my" SIDE -> side_mine
from_me: CLOSEW ("to" | "from")? "you" | FARW "away"? ("from" "you")?
       | CLOSEW ("to" | "from")? "me" -> far_mine
       | FARW "away"? "from" "me" -> near_mine
middle: "in" "the" MIDDLE
next_to: ("next" "to" | "beside" | "by" | "near" "to"? | "close" "to") ref
between: "between" ref "and" ref
of_side: ("to" | "on") "the" SIDE "of" ref | SIDE "of" ref
       | "behind" ref -> behind
       | "in" "front" "of" ref -> in_front

PUSH: "push" | "pushed" | "pushes" | "pushing"
PULL: "pull" | "pulled" | "pulls" | "pulling"
GRASPV: "grasp" | "grasped" | "grasping" | "grab" | "grabbed" | "grabbing" | "take" | "takes"
      | "took" | "taking" | "pick" " up" | "picked" " up" | "picking" " up"
ABOVE: "above"
PLACEW: "leftmost" | "rightmost" | "left" | "right" | "nearest" | "closest" | "nearer" | "near"
      | "farthest" | "furthest" | "far" | "middle"
SIDE: "left" | "right"
CLOSEW: "nearest" | "closest"
FARW: "farthest" | "furthest"
MIDDLE: "middle" | "centre" | "center"
GRASP_KIND: "top" | "side"
GENERIC: "thing" | "one" | "object"
HOOK: "hook"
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


_PARSER = Lark(GRAMMAR, parser="earley", lexer="dynamic")


#: words a sentence may have (after fillers): parsing takes time with its length, and
#: references nest ("the ball next to the box next to ..."); no sentence of the corpus
#: has more than 12
MAX_WORDS = 60


def parse(text: str) -> list[Meaning]:
    """The clauses of ``text`` (see the module docstring)."""
    return understand(text)[0]


def understand(text: str) -> tuple[list[Meaning], Reading]:
    """The clauses of ``text`` and how it was read (``services.language.spelling``: fillers
    dropped, synonyms and misspellings read as known words; of a misspelling's readings,
    the first that parses)."""
    if re.search(r"(^|[^\w-])-\d", text):  # "object -1": "-" is otherwise a word's hyphen
        raise NotUnderstood("an object's number is 1 or more")
    options = readings(text)
    unknown = unknown_words(options[0].text)
    if unknown:
        raise UnknownWords(unknown)
    if not options[0].text:
        raise NotUnderstood("say something: a question or a command")
    if len(options[0].text.split()) > MAX_WORDS:  # bounded work per sentence (Earley)
        raise NotUnderstood(f"that is more than {MAX_WORDS} words: say it in shorter sentences")
    first_reason: NotUnderstood | None = None
    for reading in options:
        try:
            return _meanings(reading.text), reading
        except NotUnderstood as exc:
            first_reason = first_reason or exc
    if options[0].corrected:  # no reading parses: the words read as others were not typos
        raise UnknownWords(list(options[0].corrected))  # ("how old are you": not "hold")
    raise first_reason  # none parses: the likeliest reading's reason


def _meanings(clean: str) -> list[Meaning]:
    try:
        tree = _PARSER.parse(clean)
    except exceptions.LarkError as exc:
        raise NotUnderstood(f"I know every word of {clean!r} but not the sentence") from exc
    except RecursionError as exc:  # nested deeper than Python's stack, within MAX_WORDS
        raise NotUnderstood("that sentence nests too deeply: say it in shorter ones") from exc
    try:
        return ToMeaning().transform(tree)
    except exceptions.VisitError as exc:
        if isinstance(exc.orig_exc, NotUnderstood):
            raise exc.orig_exc from None
        raise
