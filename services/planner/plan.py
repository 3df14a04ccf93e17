"""Multi-step planning over effect prototypes (thesis 3.6, Algorithm 2, Fig. 3.11-3.12).

A state is an object's feature vector (the perception layout, raw units). Applying an
effect E_j to a state predicts the next one: the state plus E_j's prototype mean (in raw
units) on E_j's consistent features; with d_mm the features E_j marks '*' are dropped from
every later comparison (they became unpredictable), as Fig. 3.11 describes; with d_pm and
d_e the whole mean is added (Algorithm 2's else branch). Each effect is produced by the
behavior the affordance SVMs give the highest probability of producing it on the
(predicted) state; an effect no behavior produces with probability >= ``min_probability``
is not available there.

Search: breadth first over effect sequences up to ``max_depth`` (5, as the thesis). At a
node, the needed change f = goal - state (on the goal's features) ranks
the effects by the chosen distance d(f, E_j) (Algorithm 2 picks the nearest); the
``beam`` nearest are expanded. The first node whose remaining change is within
``threshold`` ends the search (shallowest plan; ties go to the likelier one).

Pruning: the effects are ranked on the goal's features only (the other 131 would ask for
no change and let histogram noise choose); a position goal never takes grasped, knocked or
disappeared (the object does not end on the table); a predicted state outside ``bounds``
(the table) is dropped; a state within half the tolerance of one already reached (on the
goal's features) is not expanded again, so a push left then right is not a step towards
anything.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from collections.abc import Callable

import numpy as np

from bus_schema.sim import EFFECTS
from core import distances

#: behavior -> 8 effect probabilities (EFFECTS order) for a raw feature vector
Predictor = Callable[[np.ndarray], dict[str, np.ndarray]]
NEVER_PLANNED = ("no-change",)  # changes nothing: never a step towards a goal


@dataclasses.dataclass
class PlanPrototypes:
    """What the planner needs of the effect prototypes, in raw feature units."""

    categories: list[str]
    means: np.ndarray  # C x F raw-unit mean change
    variances: np.ndarray  # C x F raw-unit variance
    consistent: np.ndarray  # C x F bool, not '*'
    members: list[np.ndarray]  # per category, its instances' raw effect vectors
    floor: np.ndarray | None = None  # per feature, the variance floor in raw units

    def index(self, effect: str) -> int:
        return self.categories.index(effect)

    @functools.cached_property
    def background(self) -> tuple[np.ndarray, np.ndarray]:
        """Every category's members pooled (mean, variance): d_mm scores '*' features
        under it. Computed once per prototype set, not per search node."""
        return distances.background(self.means, self.variances, [len(m) for m in self.members])


@dataclasses.dataclass
class PlanGoal:
    """Target values of some features (``features``: indices, ``values``: raw), or an
    effect to bring about (``effect``: its name; reached when a step predicts it)."""

    features: np.ndarray = dataclasses.field(default_factory=lambda: np.array([], dtype=int))
    values: np.ndarray = dataclasses.field(default_factory=lambda: np.array([]))
    effect: str = ""
    tolerance: np.ndarray | None = None  # per goal feature (raw units); default: threshold


@dataclasses.dataclass
class Step:
    behavior: str
    effect: str
    probability: float
    distance: float
    state: np.ndarray  # predicted state after the step


@dataclasses.dataclass
class Plan:
    found: bool
    steps: list[Step]
    remaining: float  # norm of the goal change left (goal features, raw units)
    expanded: int  # search nodes visited
    reason: str = ""

    @property
    def probability(self) -> float:
        return float(np.prod([s.probability for s in self.steps])) if self.steps else 1.0


def effect_distance(
    kind: str, f: np.ndarray, protos: PlanPrototypes, j: int, compare: np.ndarray
) -> float:
    """d(f, E_j) over the compared features (thesis Eq. 3.11-3.13; the Gaussian form and
    the '*' features' background are ``core.distances``'s)."""
    if kind in ("d_mm", "d_pm"):
        floor = protos.floor if protos.floor is not None else distances.VARIANCE_FLOOR
        own = distances.gaussian_terms(f, protos.means[j], protos.variances[j], floor)
        if kind == "d_mm":
            bg = distances.gaussian_terms(f, *protos.background, floor)
            own = np.where(protos.consistent[j], own, bg)
        return float(own[compare].sum())
    if kind == "d_e":
        members = protos.members[j][:, compare]
        return float(np.min(np.linalg.norm(members - f[compare], axis=1)))
    raise ValueError(f"distance must be one of {distances.DISTANCES}, got {kind!r}")


def _seen(goal: PlanGoal, seen: list[np.ndarray], state: np.ndarray) -> bool:
    """Whether a state already reached lies within half the goal's tolerance of ``state``
    on every goal feature (to the goal they are the same place)."""
    near = goal.tolerance / 2 if goal.tolerance is not None else 0.005
    here = state[goal.features]
    return any(bool(np.all(np.abs(here - other) <= near)) for other in seen)


def _needed(goal: PlanGoal, state: np.ndarray, size: int) -> np.ndarray:
    f = np.zeros(size)
    f[goal.features] = goal.values - state[goal.features]
    return f


def _remaining(goal: PlanGoal, state: np.ndarray) -> tuple[float, bool]:
    """(norm of what is left on the goal's features, whether the goal holds). Every goal
    feature is predicted at every step (see ``plan``), so none is ever skipped here."""
    if goal.features.size == 0:
        return 0.0, False
    left = np.abs(goal.values - state[goal.features])
    tol = goal.tolerance if goal.tolerance is not None else np.zeros_like(left)
    return float(np.linalg.norm(left)), bool(np.all(left <= tol))


#: effects that cannot take an object to a place on the table (it ends in the hand, on its
#: side, or out of sight): never steps towards a position goal
NOT_FOR_POSITION = ("grasped", "knocked", "disappeared")


def _options(goal, protos, probabilities, f, on_goal, distance, min_probability, counter):
    """The effects worth trying from a node, each with the behavior likeliest to bring it
    about: (distance to what the goal names, -p, tie-break, j, effect, behavior, p)."""
    options = []
    for j, effect in enumerate(protos.categories):
        if effect in NEVER_PLANNED and effect != goal.effect:
            continue
        if not goal.effect and effect in NOT_FOR_POSITION:
            continue
        column = EFFECTS.index(effect)
        behavior, p = max(
            ((b, float(v[column])) for b, v in probabilities.items()), key=lambda bp: bp[1]
        )
        if p < min_probability:
            continue  # no behavior produces this effect here
        if goal.effect:
            d = 0.0 if effect == goal.effect else 1.0
        else:
            d = effect_distance(distance, f, protos, j, on_goal)  # what the goal names
        options.append((d, -p, next(counter), j, effect, behavior, p))
    return options


def _successor(state, protos, j: int, on_goal, distance: str) -> np.ndarray:
    """The state effect ``j`` is predicted to lead to. With d_mm (Fig. 3.11) the features
    E_j marks '*' are not predicted (the search compares only the goal's features, so they
    drop out of every later comparison); on the goal's own features the mean stays the best
    guess (else a move that is '*' on x, as the thesis's moved-right, would leave x unknown
    for good), and execution checks it against where the object went."""
    mean = protos.means[j]
    if distance == "d_mm":
        keep = protos.consistent[j] | on_goal
        return state + np.where(keep, mean, 0.0)
    return state + mean


def plan(
    state: np.ndarray,
    goal: PlanGoal,
    protos: PlanPrototypes,
    predict: Predictor,
    *,
    distance: str = "d_mm",
    max_depth: int = 5,
    beam: int = 3,
    min_probability: float = 0.2,
    threshold: float = 0.04,
    bounds: dict[int, tuple[float, float]] | None = None,
    avoid: frozenset[str] = frozenset(),
) -> Plan:
    """Search a sequence of behaviors taking ``state`` to ``goal`` (module docstring);
    ``avoid``: behaviors not taken as the first step (execution saw them do nothing from
    here: ``services.planner.execute``)."""
    if distance not in distances.DISTANCES:
        raise ValueError(f"distance must be one of {distances.DISTANCES}, got {distance!r}")
    if not 1 <= max_depth <= 5:
        raise ValueError(f"max_depth must be in [1, 5] (the thesis's limit), got {max_depth}")
    if goal.tolerance is None and goal.features.size:
        goal = dataclasses.replace(goal, tolerance=np.full(goal.features.size, threshold))
    size = len(state)
    start = np.asarray(state, dtype=float)
    frontier: list[tuple[np.ndarray, list[Step]]] = [(start, [])]
    expanded = 0
    best_left, already = _remaining(goal, start)
    best_steps: list[Step] = []
    if already:
        return Plan(True, [], best_left, 0, "the goal holds already")
    counter = itertools.count()
    on_goal = np.zeros(size, dtype=bool)
    on_goal[goal.features] = True
    seen = [start[goal.features]]
    for _depth in range(max_depth):
        children = []
        for node_state, steps in frontier:
            expanded += 1
            probabilities = predict(node_state)
            if not steps and avoid:  # the root: what did nothing here is not tried again
                probabilities = {b: p for b, p in probabilities.items() if b not in avoid}
            f = _needed(goal, node_state, size)
            options = _options(goal, protos, probabilities, f, on_goal, distance,
                               min_probability, counter)  # fmt: skip
            options.sort()
            for d, _, _, j, effect, behavior, p in options[:beam]:
                nxt = _successor(node_state, protos, j, on_goal, distance)
                if bounds and any(not lo <= nxt[i] <= hi for i, (lo, hi) in bounds.items()):
                    continue  # the object would leave the table (or the arm's reach)
                if goal.features.size:
                    if _seen(goal, seen, nxt):
                        continue  # a place already reached by a shorter or likelier path
                    seen.append(nxt[goal.features])
                path = steps + [Step(behavior, effect, p, float(d), nxt)]
                if goal.effect:
                    if effect == goal.effect:
                        return Plan(True, path, 0.0, expanded)
                else:
                    left, done = _remaining(goal, nxt)
                    if done:
                        return Plan(True, path, left, expanded)
                    if left < best_left:
                        best_left, best_steps = left, path
                children.append((nxt, path))
        if not children:
            break
        frontier = children
    why = (
        f"no sequence of at most {max_depth} effects reaches the goal "
        f"(closest: {best_left:.3f} left)"
    )
    return Plan(False, best_steps, best_left, expanded, why)
