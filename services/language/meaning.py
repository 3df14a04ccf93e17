"""What a clause means once parsed (``grammar.parse``): the contract's ``Meaning`` (one of
``KINDS``) and the object it refers to (``Ref``), both in ``bus_schema.language`` since
they travel in every ``ask`` reply; here, how a reference is said back."""

from __future__ import annotations

from bus_schema.language import KINDS, Meaning, Ref  # noqa: F401  (grammar.Meaning, ...)
from services.language.lexicon import SUPERLATIVE


def ref_words(ref: Ref) -> str:
    """The reference as said back: "object 3", "it", "the tallest box"."""
    if ref.number is not None:
        return f"object {ref.number}"
    if ref.it:
        return "it"
    graded = (SUPERLATIVE[ref.most],) if ref.most else ()
    return " ".join(("the", *graded, *ref.adjectives, ref.noun or "one"))
