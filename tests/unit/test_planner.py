"""The planner's search on a small world whose answers are known (thesis Fig. 4.3)."""

from __future__ import annotations

import numpy as np
import pytest

from bus_schema.sim import EFFECTS
from services.planner import plan as planning

# features: pos_x, pos_y, noise (inconsistent in every push), presence
X, Y, NOISE = 0, 1, 2
PUSHES = {
    "moved-left": ("push-left", [0.0, -0.2, 0.0, 0.0]),
    "moved-right": ("push-right", [0.0, 0.2, 0.0, 0.0]),
    "moved-forward": ("push-forward", [-0.2, 0.0, 0.0, 0.0]),
    "pulled": ("pull", [0.2, 0.0, 0.0, 0.0]),
    "grasped": ("top-grasp", [0.0, 0.0, 0.1, 0.0]),
}


def world(reach_x=(-0.55, -0.1)):
    cats = list(PUSHES)
    means = np.array([PUSHES[c][1] for c in cats])
    variances = np.full(means.shape, 1e-4)
    variances[:, NOISE] = 0.5  # a feature no push changes predictably
    consistent = variances < 0.01
    rng = np.random.default_rng(0)
    members = [
        m + rng.normal(0, np.sqrt(v), (20, 4)) for m, v in zip(means, variances, strict=True)
    ]
    protos = planning.PlanPrototypes(cats, means, variances, consistent, members)

    def predict(state):
        reachable = reach_x[0] <= state[X] <= reach_x[1]
        out = {}
        for effect, (behavior, _) in PUSHES.items():
            p = np.zeros(len(EFFECTS))
            p[EFFECTS.index(effect if reachable else "no-change")] = 0.9
            p[EFFECTS.index("no-change")] += 0.1
            out[behavior] = p
        return out

    return protos, predict


def goal_at(x, y, tol=0.04):
    return planning.PlanGoal(np.array([X, Y]), np.array([x, y]), tolerance=np.full(2, tol))


def test_push_right_then_forward_as_in_fig_4_3():
    protos, predict = world()
    start = np.array([-0.3, 0.0, 0.0, 1.0])
    result = planning.plan(start, goal_at(-0.5, 0.2), protos, predict)
    assert result.found
    assert sorted(s.behavior for s in result.steps) == ["push-forward", "push-right"]
    assert result.steps[-1].state[[X, Y]] == pytest.approx([-0.5, 0.2])
    assert result.probability == pytest.approx(0.81)


@pytest.mark.parametrize("distance", ["d_mm", "d_pm", "d_e"])
def test_every_distance_plans_in_this_clean_world(distance):
    protos, predict = world()
    start = np.array([-0.3, 0.0, 0.0, 1.0])
    assert planning.plan(start, goal_at(-0.3, -0.4), protos, predict, distance=distance).found


def test_inconsistent_features_leave_later_comparisons_with_d_mm():
    protos, predict = world()
    start = np.array([-0.3, 0.0, 0.0, 1.0])
    result = planning.plan(start, goal_at(-0.3, 0.2), protos, predict)
    step = result.steps[0]
    assert step.state[NOISE] == 0.0  # the '*' mean was not added


def test_a_goal_beyond_five_steps_fails_with_a_reason():
    protos, predict = world(reach_x=(-10, 10))
    start = np.array([-0.3, 0.0, 0.0, 1.0])
    result = planning.plan(start, goal_at(-0.3, 1.5), protos, predict)
    assert not result.found and "at most 5 effects" in result.reason
    assert result.remaining == pytest.approx(0.5, abs=0.05)  # 5 pushes of 0.2 got closest


def test_unreachable_objects_cannot_be_pushed():
    protos, predict = world()
    start = np.array([-0.62, 0.0, 0.0, 1.0])  # beyond reach: every behavior is no-change
    result = planning.plan(start, goal_at(-0.62, 0.2), protos, predict)
    assert not result.found and result.steps == []


def test_the_reach_limit_shapes_the_plan():
    """From far away the object must first be pulled into reach before a side push."""
    protos, predict = world(reach_x=(-0.45, -0.1))
    start = np.array([-0.44, 0.0, 0.0, 1.0])
    result = planning.plan(start, goal_at(-0.24, 0.2), protos, predict)
    assert result.found and len(result.steps) == 2


def test_an_effect_goal_and_a_goal_that_holds_already():
    protos, predict = world()
    start = np.array([-0.3, 0.0, 0.0, 1.0])
    grasp = planning.plan(start, planning.PlanGoal(effect="grasped"), protos, predict)
    assert grasp.found and [s.behavior for s in grasp.steps] == ["top-grasp"]
    here = planning.plan(start, goal_at(-0.3, 0.0), protos, predict)
    assert here.found and here.steps == [] and here.reason == "the goal holds already"


def test_bad_arguments():
    protos, predict = world()
    start = np.zeros(4)
    with pytest.raises(ValueError, match="distance"):
        planning.plan(start, goal_at(0, 0), protos, predict, distance="d_x")
    with pytest.raises(ValueError, match="max_depth"):
        planning.plan(start, goal_at(0, 0), protos, predict, max_depth=6)


def test_predicted_states_off_the_table_are_pruned():
    protos, predict = world()
    start = np.array([-0.3, 0.0, 0.0, 1.0])
    on_table = planning.plan(start, goal_at(-0.5, 0.2), protos, predict, bounds={X: (-0.55, 0.0)})
    assert on_table.found
    beyond = planning.plan(start, goal_at(-0.5, 0.2), protos, predict, bounds={X: (-0.45, 0.0)})
    assert not beyond.found  # the goal lies where the object would fall off
    assert all(s.state[X] >= -0.45 for s in beyond.steps)


def test_a_position_goal_never_takes_an_effect_that_leaves_the_table():
    protos, predict = world()
    j = protos.index("grasped")  # a grasp that (in this world) also carries the object 20 cm
    protos.means[j, X] = -0.2  # forward, as the push does, and likelier

    def surer_grasp(state):
        out = predict(state)
        out["top-grasp"] = out["top-grasp"] * 0 + np.eye(len(EFFECTS))[EFFECTS.index("grasped")]
        return out

    start = np.array([-0.3, 0.0, 0.0, 1.0])
    result = planning.plan(start, goal_at(-0.5, 0.0), protos, surer_grasp)
    assert result.found and [s.behavior for s in result.steps] == ["push-forward"]


def test_a_state_reached_before_is_not_expanded_again():
    protos, predict = world()
    # 5 cm away: no push (20 cm each) gets within 4 cm; a push and its opposite return to a
    # state already seen, so the search runs out of new states instead of circling
    result = planning.plan(np.array([-0.3, 0.0, 0.0, 1.0]), goal_at(-0.3, 0.05), protos, predict)
    assert not result.found
    # beam 3 over 4 moves: 1 + 3 + 9 + ... nodes without merging; the distinct places on a
    # 20 cm grid within 5 steps that the beam visits are far fewer
    assert result.expanded < 1 + 3 + 9 + 27 + 81


def test_a_tool_push_is_chosen_where_it_is_the_likelier_way():
    """Beyond the hand's reach a tool that reaches further moves the object; where both
    reach, the likelier of the two takes each step (thesis 5.1's tool sentences)."""
    protos, hand = world(reach_x=(-0.45, -0.1))

    def with_tool(state):
        out = hand(state)
        p = np.zeros(len(EFFECTS))
        p[EFFECTS.index("moved-left" if state[X] >= -0.62 else "no-change")] = 0.7
        p[EFFECTS.index("no-change")] += 0.3
        out["tool-push-left"] = p
        return out

    far = np.array([-0.58, 0.0, 0.0, 1.0])  # no hand reaches it
    assert not planning.plan(far, goal_at(-0.58, -0.2), protos, hand).found
    result = planning.plan(far, goal_at(-0.58, -0.2), protos, with_tool)
    assert result.found and [s.behavior for s in result.steps] == ["tool-push-left"]
    assert result.probability == pytest.approx(0.7)
    near = np.array([-0.3, 0.0, 0.0, 1.0])  # the hand's push is likelier (0.9 > 0.7)
    result = planning.plan(near, goal_at(-0.3, -0.2), protos, with_tool)
    assert [s.behavior for s in result.steps] == ["push-left"]
    # execution saw the hand's push do nothing here: the re-plan's first step is the tool's
    result = planning.plan(near, goal_at(-0.3, -0.2), protos, with_tool, avoid={"push-left"})
    assert [s.behavior for s in result.steps] == ["tool-push-left"]
    both = frozenset({"push-left", "tool-push-left"})  # nothing else moves it left from here
    result = planning.plan(near, goal_at(-0.3, -0.2), protos, with_tool, avoid=both)
    assert "push-left" not in [s.behavior for s in result.steps[:1]]
    assert "tool-push-left" not in [s.behavior for s in result.steps[:1]]
