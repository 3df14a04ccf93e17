"""Every field of the contract that carries a word of a closed list (a behavior, an effect,
a noun, an adjective or its pair, a clause's kind) is typed by the contract's ``Literal``
(``bus_schema.words``), in replies as in requests: no bare ``str`` where such a word goes."""

from __future__ import annotations

import importlib
import pkgutil
import typing

import msgspec
import pytest

import bus_schema
from bus_schema import words

#: field name -> the words it may carry ("" is the contract's no-word, ``words.NoWord``)
WORD_FIELDS = {
    "behavior": words.BEHAVIORS + words.TOOL_BEHAVIORS + ("push", "grasp"),
    # keyed by behavior; the adverbs' results then by each behavior's adverb pairs
    "behaviors": words.BEHAVIORS + words.TOOL_BEHAVIORS + words.ADVERB_PAIRS,
    "effect": words.EFFECTS,
    "effects": words.EFFECTS,
    "label": words.EFFECTS + words.NOUNS + words.ADJECTIVES + words.ADVERBS,
    "labels": words.BEHAVIORS + words.TOOL_BEHAVIORS + words.EFFECTS,
    "planned": words.EFFECTS,
    "observed": words.EFFECTS,
    "noun": words.NOUNS,
    "nouns": words.NOUNS,
    "alternative": words.NOUNS,
    "adjective": words.ADJECTIVES,
    "adjectives": words.PAIRS + words.ADJECTIVES,
    "confidences": words.PAIRS,
    "pair": words.PAIRS,
}
#: (struct, field) that carry one of these names for something else, and why
OTHER_MEANING = {
    ("PrototypeTables", "effects"): "values are prototype strings (symbols per column)",
    ("PrototypeTables", "nouns"): "values are prototype strings (symbols per column)",
    ("PrototypeTables", "adjectives_a48"): "values are prototype strings",
}


def _structs(package) -> list[type[msgspec.Struct]]:
    seen: dict[type, None] = {}
    for info in pkgutil.iter_modules(package.__path__):
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        for obj in vars(module).values():
            if isinstance(obj, type) and issubclass(obj, msgspec.Struct):
                if obj.__module__.startswith(package.__name__):
                    seen[obj] = None
    return list(seen)


def _leaves(tp) -> list:
    """The leaf types of an annotation: through lists, tuples, dicts (keys and values),
    unions and Annotated; a Literal is a leaf, a Struct too."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _leaves(typing.get_args(tp)[0])
    if origin is typing.Literal:
        return [tp]
    if origin is not None:
        return [leaf for arg in typing.get_args(tp) if arg is not Ellipsis for leaf in _leaves(arg)]
    return [tp]


def word_violations(structs) -> list[str]:
    """'Struct.field: why' of each word field typed loosely (a bare str) or allowing a
    word outside its list."""
    out = []
    for struct in structs:
        hints = typing.get_type_hints(struct, include_extras=True)
        for field in struct.__struct_fields__:
            allowed = WORD_FIELDS.get(field)
            if allowed is None or (struct.__name__, field) in OTHER_MEANING:
                continue
            for leaf in _leaves(hints[field]):
                if leaf is str:
                    out.append(f"{struct.__name__}.{field}: a bare str where a word goes")
                elif typing.get_origin(leaf) is typing.Literal:
                    stray = set(typing.get_args(leaf)) - set(allowed) - {""}
                    if stray:
                        out.append(f"{struct.__name__}.{field}: {sorted(stray)} not its words")
    return out


def test_every_word_field_of_the_contract_is_typed_by_its_literal():
    structs = _structs(bus_schema)
    assert len(structs) > 100  # the walk found the contract
    assert word_violations(structs) == []


def test_a_planted_bare_str_word_field_is_found():
    class Planted(msgspec.Struct):
        behavior: str
        labels: dict[str, dict[words.Effect, int]]
        noun: words.Noun | words.NoWord = ""

    class Stray(msgspec.Struct):
        effect: typing.Literal["moved-left", "flew-away"]

    found = word_violations([Planted, Stray])
    assert found == [
        "Planted.behavior: a bare str where a word goes",
        "Planted.labels: a bare str where a word goes",
        "Stray.effect: ['flew-away'] not its words",
    ]


@pytest.mark.parametrize(
    ("field", "words_of"),
    [("KINDS", "bus_schema.language"), ("BEHAVIORS", "bus_schema.sim")],
)
def test_the_word_lists_are_the_same_objects_wherever_the_contract_names_them(field, words_of):
    assert getattr(importlib.import_module(words_of), field) is getattr(words, field)


def test_a_reply_with_a_word_off_its_list_is_refused_by_the_client_decoder():
    from bus_schema.language import Clause

    good = {
        "kind": "what_is",
        "status": "ok",
        "meaning": {"kind": "what_is", "ref": {"number": 3}},
        "answer": "a box",
    }
    assert msgspec.convert(good, Clause).meaning.ref.number == 3
    with pytest.raises(msgspec.ValidationError, match="kind"):
        msgspec.convert({**good, "kind": "what_was"}, Clause)
