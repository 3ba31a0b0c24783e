"""The behaviour's bookkeeping: where it searches, and what it learns between trials."""
import numpy as np
import pytest

from myotact.bench.geometry import nominal_geometry
from myotact.participants import Participant, Population
from myotact.participants.policy import TaskKnowledge

KNOW = TaskKnowledge.from_geometry(nominal_geometry())


def person(condition, seed=0):
    p = Participant(Population().draw("T01", condition, np.random.default_rng(seed)))
    p.learn_calibration({"lower_flexor": 0.01, "upper_flexor": 0.1, "lower_extensor": 0.01,
                         "upper_extensor": 0.1})
    return p


def test_search_goes_deeper_first():
    """After an empty closure the next position is deeper along the approach (the reach
    undershoots, the grasp window is narrow along the approach and wide sideways)."""
    p = person("standard")
    p.begin_trial(KNOW, np.random.default_rng(1), 0)
    pat = p.policy.search_offsets
    lateral, along = pat[0]
    assert lateral == 0.0 and along > 0.01
    firsts = [pat[3 * k][1] for k in range(4)]
    assert firsts == sorted(firsts) and firsts[-1] > 3 * firsts[0]


@pytest.mark.parametrize("condition, success, learns", [
    ("tactile", False, True),      # with feedback every carried grasp teaches
    ("standard", False, False),    # without: only a trial the experimenter ended
    ("standard", True, True)])
def test_aim_learned_from_the_carried_grasp(condition, success, learns):
    p = person(condition)
    p.begin_trial(KNOW, np.random.default_rng(1), 0)
    pol = p.policy
    offset = np.array([0.02, -0.01, 0.005])
    pol.good_grasp = pol.first_belief + offset
    p.end_trial(success=success)
    rate = pol.p.aim_learning_rate if condition == "tactile" else pol.p.kr_learning_rate
    expected = rate * np.array([0.02, -0.01, 0.0]) if learns else np.zeros(3)
    np.testing.assert_allclose(p.aim_correction, expected)
    # the next trial aims where it learned to
    p.begin_trial(KNOW, np.random.default_rng(2), 1)
    np.testing.assert_allclose(p.policy.first_aim, np.asarray(KNOW.grasp_pos) + expected)


def test_nothing_learned_with_vision_or_without_a_carried_grasp():
    p = person("tactile")
    p.begin_trial(KNOW, np.random.default_rng(1), 0, vision=True)
    p.policy.good_grasp = p.policy.first_belief + 0.02
    p.end_trial(success=True)
    p.begin_trial(KNOW, np.random.default_rng(1), 1)
    p.end_trial(success=True)                    # no grasp carried to the set-down
    np.testing.assert_array_equal(p.aim_correction, np.zeros(3))
