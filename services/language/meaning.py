"""What a clause means once parsed (``grammar.parse``): the contract's ``Meaning`` (one of
``KINDS``) and the object it refers to (``Ref``), both in ``bus_schema.language`` since
they travel in every ``ask`` reply; here, how a reference is said back."""

from __future__ import annotations

import msgspec

from bus_schema.language import KINDS, Meaning, Ref  # noqa: F401  (grammar.Meaning, ...)
from services.language import places
from services.language.lexicon import SUPERLATIVE


class UnknownWords(ValueError):
    def __init__(self, words: list[str]):
        self.words = words
        super().__init__(f"unknown words: {words}")


class NotUnderstood(ValueError):
    """Every word is known but the sentence is none of the forms."""


def ref_words(ref: Ref) -> str:
    """The reference as said back: "object 3", "it", "the tallest box", "the one next to
    object 2"."""
    if ref.number is not None:
        return f"object {ref.number}"
    if ref.it:
        return "it"
    graded = (SUPERLATIVE[ref.most],) if ref.most else ()
    where = places.words(ref, ref_words)
    said = ("the", *graded, *ref.adjectives, ref.noun or "one", where)
    return " ".join(w for w in said if w)


def replaced_at(value, path: tuple[str, ...], ref: Ref):
    """``value`` (a ``Meaning`` or a ``Ref``) with the reference at ``path`` (field names,
    ``between0`` / ``between1`` for the two of "between") replaced by ``ref``."""
    if not path:
        return ref
    head, rest = path[0], path[1:]
    if head.startswith("between"):
        k = int(head.removeprefix("between"))
        pair = list(value.between)
        pair[k] = replaced_at(pair[k], rest, ref)
        return msgspec.structs.replace(value, between=tuple(pair))
    return msgspec.structs.replace(value, **{head: replaced_at(getattr(value, head), rest, ref)})
