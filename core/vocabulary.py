"""The words the robot learns, shared by the concept service (which learns them) and the
language service (which speaks them): the adjective pairs of thesis 3.4.2 (Table 4.6)."""

from __future__ import annotations

#: Each pair is one binary adjective concept: its two words, the first before the dash.
PAIRS = ("edgy-round", "short-tall", "thin-thick")
#: Each adjective word -> its pair.
PAIR_OF = {word: pair for pair in PAIRS for word in pair.split("-")}
