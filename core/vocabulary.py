"""The words the robot learns, shared by the concept service (which learns them) and the
language service (which speaks them): the nouns of thesis 3.2 and the adjective pairs of
3.4.2 (Table 4.6)."""

from __future__ import annotations

#: The nouns the objects are given (thesis 3.2, Fig. 3.6).
NOUNS = ("ball", "box", "cup", "cylinder")
#: Each pair is one binary adjective concept: its two words, the first before the dash.
PAIRS = ("edgy-round", "short-tall", "thin-thick")
#: Each adjective word -> its pair.
PAIR_OF = {word: pair for pair in PAIRS for word in pair.split("-")}
