"""The language service's grammar on the forms it knows and their paraphrases: each
paraphrase must mean exactly what the plain form means (the same ``Meaning``)."""

from __future__ import annotations

import pytest

from services.language import grammar

PARAPHRASES = {
    "what is object 2": [
        "what's object 2?",
        "What is object number 2?",
        "tell me what object 2 is",
        "please tell me what the object 2 is",
        "what kind of object is object 2",
        "what sort of thing is object 2?",
    ],
    "is the cylinder tall": [
        "Is the cylinder tall?",
        "is the cylinder tall or not",
        "tell me whether the cylinder is tall",
        "can you tell me if the cylinder is tall",
        "the cylinder is tall?",
    ],
    "which objects are round": [
        "which ones are round?",
        "which are round",
        "what objects are round",
        "which of the objects are round",
        "which things are the round ones",
    ],
    "which objects are boxes": [
        "which ones are boxes",
        "which are boxes?",
        "what objects are boxes",
        "which of the things are boxes",
        "what things are boxes",
    ],
    "what happens if i push the ball left": [
        "What happens if you push the ball to the left?",
        "what would happen if i pushed the ball left",
        "what will happen when you push the ball towards the left",
        "what happens when we push the ball left",
        "what would happen if you pushed the ball to the left?",
    ],
    "what can i do to make the box move forward": [
        "how can i make the box move forward",
        "what should i do to make the box move away",
        "how do i make the box move forward?",
        "what must i do to make the box moves forward",
        "how should i make the box move away",
    ],
    "push the tall box left": [
        "please push the tall box to the left",
        "can you push the tall box left please",
        "could you push the tall box towards the left?",
        "would you please push the tall box left",
        "push the tall box to the left, please",
    ],
    "pick up the ball": [
        "grasp the ball",
        "grab the ball",
        "please grab the ball",
        "could you pick up the ball?",
        "can you grasp the ball please",
    ],
    "which box is the tallest": [
        "Which box is the tallest?",
        "what box is the tallest",
        "which box is the tallest box",
        "tell me which box is the tallest",
        "which box is the tallest one?",
    ],
    "which is the roundest": [
        "which one is the roundest?",
        "which object is the roundest",
        "which thing is the roundest",
        "which of the objects is the roundest",
        "tell me which one is the roundest",
    ],
    "push the tallest box left": [
        "push the taller box to the left",
        "please push the tallest box left",
        "could you push the taller box towards the left?",
        "push the tallest box left please",
        "would you push the taller box to the left",
    ],
    "knock over the tall box": [
        "knock the tall box over",
        "make the tall box fall over",
        "please topple the tall box",
        "could you knock over the tall box?",
        "make the tall box fall",
        "tip the tall box over",
    ],
    "make the cup disappear": [
        "Make the cup disappear!",
        "please make the cup disappear",
        "could you make the cup disappear",
        "can you please make the cup disappear?",
        "make the cup disappear please",
    ],
    "which is the odd one out": [
        "Which one is the odd one out?",
        "what is the odd one out",
        "What's the odd one out?",
        "which doesn't belong?",
        "which object does not belong",
        "can you tell me which one is the odd one out?",
    ],
    "is the box taller than the cup": [
        "Is the box taller than the cup?",
        "tell me if the box is taller than the cup",
        "tell me whether the box is taller than the cup",
        "can you tell me whether the box is taller than the cup?",
        "please tell me if the box is taller than the cup",
    ],
    "how will the ball move if i push it left": [
        "How will the ball move if I push it to the left?",
        "how would the ball move if you pushed it left",
        "how does the ball move when i push it left",
        "how will the ball move if you push the ball towards the left",
        "how would the ball move when we pushed it to the left?",
    ],
    "push the box left with the thin cylinder": [
        "push the box to the left with the thin cylinder",
        "could you push the box left using the thin cylinder?",
        "push the box with the thin cylinder to the left",
        "please push the box towards the left with the thin cylinder",
        "push the box left with the thin cylinder please",
    ],
    "move the cup left then forward": [
        "move the cup left and then forward",
        "move the cup to the left and then away",
        "please move the cup left, after that forward",
        "make the cup move left then away from you",
        "could you move the cup to the left and forward?",
        "move the cup left next forward",
    ],
    # said from where the person stands, across the table facing the robot
    "push the ball right": [
        "push the ball to my left",
        "push the ball towards my left",
        "push the ball on my left please",
        "could you push the ball my left?",
        "push the ball to your right",
    ],
    "move the cup forward then back": [
        "move the cup towards me then away from me",
        "move the cup closer to me and then closer to you",
        "move the cup away from you and then away from me",
        "move the cup to my back then to my forward",
        "make the cup move towards me then towards you",
    ],
    "move the cup a bit left": [
        "move the cup left a bit",
        "move the cup a little to the left",
        "move the cup slightly to my right",
        "please move the cup a little bit towards the left",
        "move the cup to your left a bit",
    ],
    "move the ball far right": [
        "push the ball far right",
        "move the ball a lot to the right",
        "push the ball far to my left",
        "make the ball move to the right a lot",
        "could you push the ball towards the right far?",
    ],
}


@pytest.mark.parametrize("plain", list(PARAPHRASES))
def test_every_paraphrase_means_what_the_plain_form_means(plain):
    meaning = grammar.parse(plain)
    assert len(PARAPHRASES[plain]) >= 5
    for text in PARAPHRASES[plain]:
        assert grammar.parse(text) == meaning, text


def test_the_meanings_of_the_plain_forms():
    box = grammar.Ref(noun="box", adjectives=("tall",))
    assert grammar.parse("push the tall box left") == [
        grammar.Meaning("act", ref=box, behavior="push-left")
    ]
    (move,) = grammar.parse("move the cup to the left then towards you")
    assert move.kind == "move" and move.directions == ("left", "back")
    (can,) = grammar.parse("how can i make it move away")
    assert can.kind == "what_can" and can.effect == "moved-forward" and can.ref.it
    (one,) = grammar.parse("push the tall one right")
    assert one.ref == grammar.Ref(noun="", adjectives=("tall",)) and grammar.ref_words(one.ref) == (
        "the tall one"
    )
    (bit,) = grammar.parse("move the cup a bit to my left then far forward")
    assert bit.directions == ("right", "forward") and bit.amounts == (0.5, 1.5)
    with pytest.raises(grammar.NotUnderstood, match="takes no amount"):
        grammar.parse("what happens if i push the ball a bit left")
    assert [m.kind for m in grammar.parse("what is it and then push it left")] == [
        "what_is",
        "act",
    ]


def test_graded_references_and_effect_commands():
    (act,) = grammar.parse("pull the shortest one")
    assert act.ref == grammar.Ref(most="short") and grammar.ref_words(act.ref) == "the shortest one"
    (which,) = grammar.parse("which cylinder is the thinnest")
    assert which == grammar.Meaning("which_most", adjective="thin", noun="cylinder")
    (what,) = grammar.parse("what is the edgier box")
    assert what.ref == grammar.Ref(noun="box", most="edgy")
    (tall,) = grammar.parse("push the tallest thin cylinder right")
    assert tall.ref == grammar.Ref(noun="cylinder", adjectives=("thin",), most="tall")
    with pytest.raises(grammar.NotUnderstood):
        grammar.parse("push the tallest thinnest cylinder")  # one grade at a time
    (make,) = grammar.parse("make it come closer")
    assert make == grammar.Meaning("effect", ref=grammar.Ref(it=True), effect="pulled")
    (grab,) = grammar.parse("make object 2 be grasped")
    assert grab.effect == "grasped" and grab.ref.number == 2


def test_unknown_words_are_named_and_known_words_out_of_form_refused():
    with pytest.raises(grammar.UnknownWords) as exc:
        grammar.parse("push the ball sideways")
    assert exc.value.words == ["sideways"]
    with pytest.raises(grammar.NotUnderstood):
        grammar.parse("ball the push left")
    with pytest.raises(grammar.NotUnderstood):
        grammar.parse("move the cup my")  # a frame without a direction


def test_how_a_behavior_would_move_an_object():
    (how,) = grammar.parse("how will object 2 move if i pull it")
    assert how == grammar.Meaning("how_moves", ref=grammar.Ref(number=2), behavior="pull")
    (push,) = grammar.parse("how does it move if you push it")
    assert push.ref == grammar.Ref(it=True) and push.behavior == "push"  # every push
    (grab,) = grammar.parse("how would the cup move if i grasped it")
    assert grab.behavior == "grasp"  # parsed; the answer says grasps are not moves
    with pytest.raises(grammar.NotUnderstood, match="one object at a time"):
        grammar.parse("how will object 1 move if i push object 2 left")
    (rolls,) = grammar.parse("how fast will the ball roll if i push it")  # issue 43's corpus
    assert rolls == grammar.Meaning("how_moves", ref=grammar.Ref(noun="ball"), behavior="push")
    with pytest.raises(grammar.UnknownWords) as exc:
        grammar.parse("how will the ball wobble if i push it")
    assert exc.value.words == ["wobble"]


def test_an_instrument_goes_with_a_push_a_move_and_a_question():
    pole = grammar.Ref(noun="cylinder", adjectives=("thin",))
    (push,) = grammar.parse("push the box with the thin cylinder")
    assert push.kind == "act" and push.behavior == "push" and push.tool == pole
    (move,) = grammar.parse("move object 1 left using object 2")
    assert move.kind == "move" and move.directions == ("left",)
    assert move.tool == grammar.Ref(number=2)
    (what,) = grammar.parse("what happens if i push the ball right with it")
    assert what.kind == "what_happens" and what.behavior == "push-right" and what.tool.it
    (pull,) = grammar.parse("pull the ball with the thin cylinder")  # parsed, refused later
    assert pull.behavior == "pull" and pull.tool == pole
    with pytest.raises(grammar.NotUnderstood, match="ask without the tool"):
        grammar.parse("how will the ball move if i push it left with object 2")
    assert grammar.parse("push the ball left")[0].tool is None


# --- which view is whose, and the views names are fused from ------------------------------


def test_each_number_gets_its_own_view_and_a_blob_of_two_touching_objects_neither():
    from types import SimpleNamespace as View

    from services.language import views

    def box(x, y, w, d=0.06):
        return View(box=[x, y, 0.03, 0.0, w, d, 0.06], features=[x, y])

    # the scene of the regression: objects 2 and 3 touching, one blob 12.5 cm wide between
    blob, peg, ball = (
        box(-0.30, -0.011, 0.07, 0.125),
        box(-0.30, -0.15, 0.04),
        box(-0.30, 0.28, 0.06),
    )
    places = [(-0.30, -0.15), (-0.30, -0.05), (-0.295, 0.016), (-0.30, 0.278)]
    assert views.match(places, [blob, peg, ball]) == [peg, None, None, ball]
    # one-to-one: two objects near one box get it once (nearest asked twice gave it to both)
    lone = box(-0.30, 0.0, 0.05)
    assert views.match([(-0.30, 0.02), (-0.30, -0.07)], [lone]) == [lone, None]


def test_a_track_fuses_the_views_of_an_unmoved_object_and_starts_again_when_it_moves():
    from types import SimpleNamespace as View

    from services.language import views

    tracks = views.Tracks()
    here = [-0.30, 0.0, 0.03, 0.0, 0.05, 0.05, 0.05]
    for k in range(views.VIEWS + 3):  # jitter of a millimetre: the same object, unmoved
        tracks.update({1: View(box=[here[0] + 0.001 * (k % 2), *here[1:]], features=[k])})
    track = tracks.get(1)
    assert len(track.views) == views.VIEWS and track.views[-1][0] == views.VIEWS + 2
    kept = list(track.views)
    tracks.update({1: None})  # not seen alone this look: kept as it was
    assert tracks.get(1).views == kept
    tracks.update({1: View(box=[-0.30, 0.05, *here[2:]], features=[99])})  # moved 5 cm
    assert [v[0] for v in tracks.get(1).views] == [99]
    tracks.update({1: View(box=[-0.30, 0.05, 0.03, 0.0, 0.12, 0.05, 0.05], features=[7])})
    assert [v[0] for v in tracks.get(1).views] == [7]  # twice as wide: another view
    tracks.keep(set())
    assert tracks.get(1) is None


def test_a_word_said_is_kept_while_a_rival_leads_by_less_than_the_robot_can_tell():
    from services.language import views

    assert views.keep_said(None, {"box": 0.42, "cup": 0.38}, 0.15) == "box"  # nothing said
    assert views.keep_said("cup", {"box": 0.42, "cup": 0.38}, 0.15) == "cup"  # a near tie
    assert views.keep_said("cup", {"box": 0.60, "cup": 0.30}, 0.15) == "box"  # told apart
    assert views.keep_said("ball", {"box": 0.6, "cup": 0.4}, 0.15) == "box"  # no such word


#: one sentence of each kind of clause the grammar gives
ONE_OF_EACH = {
    "what_is": "what is object 1",
    "is_adj": "is object 1 tall",
    "which": "which objects are tall",
    "which_most": "which is the tallest",
    "compare": "is object 1 taller than object 2",
    "odd_one_out": "which is the odd one out",
    "what_happens": "what happens if i push object 1",
    "how_moves": "how will object 1 move if i pull it",
    "what_can": "how can i make object 1 move away",
    "act": "push object 1 left",
    "move": "move object 1 to the left",
    "effect": "make object 1 come closer",
    "cancel": "don't push object 1",
    "social": "hello",
    "describe": "tell me about object 1",
    "can_do": "which objects can you knock over",
    "again": "do that again",
    "clarify": "the cup",
    "history": "what did you do to object 1",
    "why": "why did you push object 1 left",
    "undo": "undo that",
    "which_tool": "what could i use to push object 1",
}


def test_every_kind_of_clause_has_one_answer_and_a_form():
    """The answerer's dispatch tables cover the grammar's kinds exactly, once each, and
    each kind is what some sentence of the grammar means."""
    from services.language import talk
    from services.language.answer import OBJECT_ANSWERS, SCENE_ANSWERS

    again = {"again", "clarify"}  # answered as the clause they repeat or complete
    tables = (set(SCENE_ANSWERS), set(OBJECT_ANSWERS), set(talk.KINDS), again)
    assert sum(len(t) for t in tables) == len(set().union(*tables))  # each kind once
    assert sorted(set().union(*tables)) == sorted(grammar.KINDS)
    assert sorted(ONE_OF_EACH) == sorted(grammar.KINDS)
    for kind, text in ONE_OF_EACH.items():
        assert [m.kind for m in grammar.parse(text)] == [kind], text
    with pytest.raises(ValueError, match="no clause of kind 'dance'"):
        grammar.Meaning("dance")


def test_forms_grown_on_the_second_set_and_the_first_sets_read_half():
    """Forms added on 2026-12-25 (services.language.grammar's docstring): each gives the
    meaning of its plain counterpart."""
    same = {
        "how tall is the box": "is the box tall",
        "would you say the box is tall": "is the box tall",
        "push ball left": "push the ball left",
        "what is object two": "what is object 2",
        "what kind of object is number 3": "what is object 3",
        "can you make the cup disappear please": "make the cup disappear",
        "what do i have to do to knock over the cup": "how can i make the cup fall over",
        "what's the best way to move the ball right": "how can i make the ball move right",
        "which one is on the left": "what is the left one",
        "what have you done so far": "what did you do",
        "put it back where it was": "undo that",
    }
    for said, plain in same.items():
        assert grammar.parse(said) == grammar.parse(plain), said
    assert grammar.parse("is object 1 a ball") == [
        grammar.Meaning(kind="is_adj", ref=grammar.Ref(number=1), noun="ball")
    ]
    cancel, act = grammar.parse("don't grasp the ball, pull it")  # a cancel, then what instead
    assert (cancel.kind, cancel.behavior, act.kind, act.behavior) == (
        "cancel",
        "grasp",
        "act",
        "pull",
    )


def test_a_correction_that_makes_no_sentence_is_named_as_unknown_and_negatives_refused():
    with pytest.raises(grammar.UnknownWords) as exc:  # "old" is no typo of "hold" here
        grammar.parse("how old are you")
    assert exc.value.words == ["old"]
    assert grammar.parse("pul the box") == grammar.parse("pull the box")  # a typo still read
    with pytest.raises(grammar.NotUnderstood, match="1 or more"):
        grammar.parse("what is object -1")
    assert grammar.parse("top-grasp object 1") == grammar.parse("top grasp object 1")
