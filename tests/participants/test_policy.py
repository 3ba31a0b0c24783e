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


def started(condition):
    """A person's policy at the start of a trial."""
    p = person(condition)
    p.begin_trial(KNOW, np.random.default_rng(1), 0)
    return p.policy


def felt(pol, t, speed=0.0, fell=False):
    """Proprioception of a wrist where it is meant to be, the motor heard at ``speed``."""
    from myotact.participants.policy import Proprioception
    return Proprioception(t, pol._target.copy(), np.zeros(3), speed, False, heard_fall=fell)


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


def test_hearing_the_object_fall_ends_the_search():
    """The cylinder's clatter on the floor tells the participant it is out of reach: they let
    go (extensor on for ``open_time_s``, flexor off), lift the hand clear and search no more."""
    from myotact.participants.policy import Phase
    pol = started("tactile")
    z0 = pol._target[2]
    for i in range(50):                                   # 0.5 s of the trial as usual
        pol.step(felt(pol, 0.01 * i), None, False)
    assert pol.phase != Phase.DONE
    acts = [pol.step(felt(pol, 0.5 + 0.01 * i, fell=True), None, False) for i in range(300)]
    assert pol.phase == Phase.DONE
    assert [e for e in pol.events if e[1] == "heard it fall"]
    opening = [a.extensor for a in acts[: int(pol.p.open_time_s / 0.01) - 1]]
    assert min(opening) > 0 and max(a.flexor for a in acts) == 0.0
    assert all(a.extensor == 0.0 for a in acts[int(pol.p.open_time_s / 0.01) + 2:])
    assert acts[-1].wrist_pos[2] > z0 + 0.07              # lifted clear, and stays there


def test_a_hand_heard_closing_by_itself_while_open_is_opened_again():
    """During the reach nothing is intended; the motor heard closing (a reflex pulse answering
    a bump of the thumb pad, or drift) is answered after the reaction time by an opening
    command for ``_REOPEN_S`` — which also disarms the slip detector — and nothing else."""
    from myotact.participants.policy import _REOPEN_S, Phase
    pol = started("tactile")
    acts = [pol.step(felt(pol, 0.01 * i), None, False) for i in range(150)]
    assert pol.phase in (Phase.START, Phase.REACH) and max(a.extensor for a in acts) == 0.0
    t0 = 1.5
    # three 60 ms pulses 0.1 s apart (5.4 cm of finger travel: more than the 4 cm that is a
    # hand "moving by itself"), then quiet: a twitch, answered by opening, not a re-zero
    burst = {i for k in range(3) for i in range(10 * k, 10 * k + 6)}
    heard, speed = [], 0.0
    for i in range(100):
        speed = 0.3 if i in burst else (-0.1 if heard and heard[-1].extensor > 0 else 0.0)
        heard.append(pol.step(felt(pol, t0 + 0.01 * i, speed), None, False))
    assert pol.phase != Phase.REZERO and pol.rezeros == 0
    opened = [i for i, a in enumerate(heard) if a.extensor > 0]
    assert opened, pol.events
    first = opened[0] * 0.01
    assert first == pytest.approx(pol._reaction, abs=0.02)      # after the reaction time
    assert len(opened) * 0.01 == pytest.approx(_REOPEN_S, abs=0.02)
    assert max(a.flexor for a in heard) == 0.0
    assert [e for e in pol.events if e[1] == "twitch"]


def test_a_hand_that_keeps_closing_after_being_opened_is_re_zeroed():
    """Drift, not a bump: the hand heard creeping shut again right after it was opened."""
    from myotact.participants.policy import Phase
    pol = started("standard")
    for i in range(150):
        pol.step(felt(pol, 0.01 * i), None, False)
    for i in range(300):                             # 3 s of creeping at 3 cm/s
        pol.step(felt(pol, 1.5 + 0.01 * i, 0.03), None, False)
        if pol.phase == Phase.REZERO:
            break
    assert pol.phase == Phase.REZERO, pol.events
    assert len([e for e in pol.events if e[1] == "twitch"]) >= 1
    assert 0.01 * i < 2.5                            # within 2.5 s


def test_a_first_twitch_early_in_the_trial_is_not_taken_for_drift():
    """The first twitch of a trial, 0.5 s in, is opened, not re-zeroed (a bug of the first
    version: the 'last reopening' started at t = −1 s, so any twitch before 1 s was a second)."""
    from myotact.participants.policy import Phase
    pol = started("tactile")
    for i in range(100):
        pol.step(felt(pol, 0.01 * i, 0.3 if 50 <= i < 56 else 0.0), None, False)
    assert pol.rezeros == 0 and pol.phase != Phase.REZERO, pol.events
    assert [e for e in pol.events if e[1] == "twitch"]
