"""The teachers of the automatic curriculum on synthetic students: bandits that find and follow the best arm, the
learning-progress signal, ALP-GMM's sampling, the smoother's per-copy state, and exact resumes."""

import json
import math
from collections.abc import Callable

import numpy as np
import pytest

from curricula.coefficients import CoefficientSpace, angles_to_coefficients
from curricula.teachers import (
    ALPGMM,
    LPUCB,
    RETURN_RANGE,
    TEACHER_NAMES,
    CoefficientSmoother,
    LearningProgress,
    RewardUCB,
    Teacher,
    make_teacher,
    normalise_linear,
    normalise_signed_log,
)

HALF_PI = math.pi / 2
LOW, HIGH = RETURN_RANGE
SPACE = CoefficientSpace(("ee_progress", "puck_progress", "ee_speed", "goal"))


def episode_return(normalised: float) -> float:
    """The return in the task's units whose linear normalisation is ``normalised``."""
    return LOW + (HIGH - LOW) * normalised


def play_arms(teacher: Teacher, mean_of: Callable[[int, int], float], updates: int, noise: float, seed: int,
              ) -> list[int]:
    """Plays ``updates`` episodes of a student whose normalised return on arm a at update t is mean_of(a, t) plus
    gaussian noise (clipped to [0, 1]); returns the arm of each episode."""
    rng = np.random.default_rng(seed)
    arms = []
    for t in range(updates):
        theta = teacher.propose()
        arm = teacher.arm_of(theta)  # type: ignore[attr-defined]
        value = min(max(mean_of(arm, t) + noise * rng.standard_normal(), 0.0), 1.0)
        teacher.update(theta, episode_return(value), value > 0.5)
        arms.append(arm)
    return arms


# ---------------------------------------------------------------------------------------------------- normalisation
def test_the_teams_return_normalisations() -> None:
    assert normalise_linear(-300.0) == 0.0
    assert normalise_linear(850.0) == 0.5
    assert normalise_linear(2000.0) == 1.0
    assert normalise_linear(-5000.0) == 0.0 and normalise_linear(1e6) == 1.0
    span = math.log(300.0) + math.log(2000.0)
    assert normalise_signed_log(0.0) == pytest.approx(math.log(300.0) / span)
    assert normalise_signed_log(100.0) == pytest.approx((math.log1p(100.0) + math.log(300.0)) / span)
    assert normalise_signed_log(-100.0) == pytest.approx((math.log(300.0) - math.log1p(100.0)) / span)
    assert normalise_signed_log(-300.0) == 0.0 and normalise_signed_log(2000.0) == 1.0


def test_learning_progress_compares_with_the_nearest_earlier_episode() -> None:
    progress = LearningProgress(dims=2, absolute=False)
    a, b = np.array([0.0, 0.0]), np.array([1.0, 1.0])
    # the first six episodes (the teams' "more than 5 entries") have no progress
    assert [progress.observe(a if k % 2 else b, 0.1 * k) for k in range(6)] == [0.0] * 6
    assert progress.observe(a, 0.9) == pytest.approx(0.9 - 0.5)  # a's latest: episode 5, 0.5
    assert progress.observe(np.array([0.9, 0.9]), 0.2) == pytest.approx(0.2 - 0.4)  # nearest: b, latest 0.4
    absolute = LearningProgress(dims=2, absolute=True)
    for _ in range(6):
        absolute.observe(a, 0.5)
    assert absolute.observe(a, 0.2) == pytest.approx(0.3)


# ---------------------------------------------------------------------------------------------------- fixed, random
def test_the_fixed_teacher_proposes_the_target() -> None:
    none = make_teacher("none", 3, 0)
    np.testing.assert_array_equal(none.propose(), [HALF_PI] * 3)
    none.update(none.propose(), 1500.0, True)
    np.testing.assert_array_equal(none.propose(), [HALF_PI] * 3)
    chosen = make_teacher("none", 3, 0, theta=[0.1, 0.2, 0.3])
    np.testing.assert_array_equal(chosen.propose(), [0.1, 0.2, 0.3])


def test_the_random_teacher_is_uniform_in_the_box_and_seeded() -> None:
    samples = np.array([make_teacher("random", 3, 5).propose() for _ in range(3)])
    np.testing.assert_array_equal(samples[0], samples[1])  # one seed, one sequence
    teacher = make_teacher("random", 3, 5)
    thetas = np.array([teacher.propose() for _ in range(4000)])
    assert thetas.min() >= 0.0 and thetas.max() <= HALF_PI
    np.testing.assert_allclose(thetas.mean(axis=0), [math.pi / 4] * 3, atol=0.03)
    np.testing.assert_allclose(thetas.std(axis=0), [HALF_PI / math.sqrt(12)] * 3, atol=0.03)
    assert not np.array_equal(make_teacher("random", 3, 6).propose(), samples[0])


# ---------------------------------------------------------------------------------------------------- bandits
@pytest.mark.parametrize("name", ["reward_ucb", "discounted_ucb", "sliding_window_ucb", "exp3"])
@pytest.mark.parametrize("arms", ["bernoulli", "gaussian"])
def test_a_bandit_finds_the_best_of_27_stationary_arms(name: str, arms: str) -> None:
    means = np.linspace(0.2, 0.6, 27)
    best = 17
    means[best] = 0.8
    teacher = make_teacher(name, 3, 1)
    rng = np.random.default_rng(2)
    for _ in range(2000):
        theta = teacher.propose()
        arm = teacher.arm_of(theta)
        value = float(rng.random() < means[arm]) if arms == "bernoulli" else means[arm] + 0.1 * rng.standard_normal()
        teacher.update(theta, episode_return(value), bool(value > 0.5))
    assert int(np.argmax(teacher.pulls)) == best
    # Exp3 keeps gamma = 10 % of its pulls uniform and learns more slowly than the UCBs (best ~1.4x the next)
    margin = 1.25 if name == "exp3" else 2.0
    assert teacher.pulls[best] > margin * np.sort(teacher.pulls)[-2]
    assert teacher.successes[best] <= teacher.pulls[best]


def test_a_non_stationary_bandit_follows_a_switch_that_plain_ucb_misses() -> None:
    # 9 arms at 0.3 but the best (0.8) and a poor one (0.3); after 5000 episodes the best falls to 0.5 and the poor
    # one rises to 0.6: plain UCB's long record of the old best keeps it there
    old_best, new_best, switch, window = 1, 7, 5000, 1500

    def mean_of(arm: int, t: int) -> float:
        if arm == old_best:
            return 0.8 if t < switch else 0.5
        return 0.6 if arm == new_best and t >= switch else 0.3

    def pulls_after_switch(name: str) -> int:
        arms = play_arms(make_teacher(name, 2, 3), mean_of, switch + window, noise=0.1, seed=4)
        return sum(arm == new_best for arm in arms[switch:])

    plain = pulls_after_switch("reward_ucb")
    assert plain < 100
    for name in ("discounted_ucb", "sliding_window_ucb", "exp3"):
        assert pulls_after_switch(name) > plain + 150, name


def test_lp_ucb_pulls_the_arm_the_student_learns_on() -> None:
    learning = 13

    def student(teacher: Teacher) -> int:
        pulls_on_learning = 0
        for _ in range(1500):
            theta = teacher.propose()
            if teacher.arm_of(theta) == learning:
                pulls_on_learning += 1
                value = min(1.0, 0.005 * pulls_on_learning)  # it learns on this arm
            else:
                value = 0.9  # the others: high but flat
            teacher.update(theta, episode_return(value), False)
        return pulls_on_learning

    by_reward = student(RewardUCB(3, 0))
    assert by_reward < 20
    assert student(LPUCB(3, 0)) > 3 * by_reward
    assert student(LPUCB(3, 0, absolute=True)) > 3 * by_reward


def test_several_copies_credit_the_arms_they_ran() -> None:
    teacher = make_teacher("lp_ucb", 3, 0, random_pulls=0, epsilon=0.0)
    thetas = [teacher.propose() for _ in range(3)]  # three copies ask before any reports
    arms = [teacher.arm_of(theta) for theta in thetas]
    assert len(set(arms)) == 3  # unpulled arms tie: drawn at random
    teacher.update(thetas[2], 100.0, False)
    teacher.update(thetas[0], 200.0, True)
    assert teacher.pulls.sum() == 2 and teacher.pulls[arms[2]] == 1 and teacher.pulls[arms[0]] == 1
    assert teacher.successes[arms[0]] == 1 and teacher.successes[arms[2]] == 0
    with pytest.raises(ValueError, match="not an arm"):
        teacher.update(np.array([0.1, 0.2, 0.3]), 0.0, False)


# ---------------------------------------------------------------------------------------------------- ALP-GMM
def test_alp_gmm_samples_where_the_learning_progress_is() -> None:
    corner = np.array([HALF_PI, 0.0, HALF_PI])
    radius = 0.7
    teacher = ALPGMM(3, 0, bootstrap=100, fit_every=50, max_components=5)
    rng = np.random.default_rng(7)
    near = []
    for _ in range(400):
        theta = teacher.propose()
        close = float(np.linalg.norm(theta - corner)) < radius
        # near the corner the return jumps from episode to episode (high absolute LP); elsewhere it is flat
        teacher.update(theta, 2000.0 * rng.random() if close else 100.0, False)
        near.append(close)
    # a uniform teacher puts ~5 % of its proposals that close to the corner; 20 % of ALP-GMM's are uniform
    assert np.mean(near[:100]) < 0.15
    assert np.mean(near[-100:]) > 0.5
    assert teacher.weights is not None and teacher.weights.shape[0] <= 5


# ---------------------------------------------------------------------------------------------------- smoother
def test_the_smoother_moves_each_copy_on_its_own() -> None:
    smoother = CoefficientSmoother(SPACE, {"goal": 1.0}, episodes=2)
    first = SPACE.coefficients(np.zeros(3))  # ee_progress alone
    assert smoother.smooth(0, first) == pytest.approx(first)  # a copy's first proposal plays at once
    goal = SPACE.coefficients(np.full(3, HALF_PI))
    halfway = smoother.smooth(0, goal)
    assert halfway == pytest.approx({"ee_progress": math.sqrt(0.5), "puck_progress": 0.0, "ee_speed": 0.0,
                                     "goal": math.sqrt(0.5)})
    assert smoother.smooth(1, goal) == pytest.approx(goal)  # copy 1 starts where it is told
    assert smoother.smooth(0, goal) == pytest.approx(goal)

    saved = json.loads(json.dumps(smoother.state_dict()))
    resumed = CoefficientSmoother(SPACE, {"goal": 1.0}, episodes=2)
    resumed.load_state_dict(saved)
    assert resumed.smooth(0, first) == smoother.smooth(0, first)
    with pytest.raises(ValueError, match="episodes"):
        CoefficientSmoother(SPACE, {"goal": 1.0}, episodes=3).load_state_dict(saved)
    with pytest.raises(ValueError, match="unit vector"):
        resumed.load_state_dict({**saved, "current": {"0": [0.5, 0.0, 0.0, 0.0]}})


def test_the_smoother_mixes_in_the_target() -> None:
    smoother = CoefficientSmoother(SPACE, {"goal": 2.0}, mix=0.25)
    mixed = smoother.smooth(0, SPACE.coefficients(np.zeros(3)))
    norm = math.hypot(0.75, 0.25)
    assert mixed == pytest.approx({"ee_progress": 0.75 / norm, "puck_progress": 0.0, "ee_speed": 0.0,
                                   "goal": 0.25 / norm})


@pytest.mark.parametrize("kwargs, message", [({}, "episodes or mix"), ({"episodes": 0}, "episodes"),
                                             ({"mix": 1.0}, "mix"), ({"mix": True}, "mix"),
                                             ({"mix": 0.5, "target": {"gaol": 1.0}}, "unknown feature"),
                                             ({"mix": 0.5, "target": {"goal": 0.0}}, "all zero")])
def test_bad_smoothers_are_refused(kwargs: dict, message: str) -> None:
    target = kwargs.pop("target", {"goal": 1.0})
    with pytest.raises(ValueError, match=message):
        CoefficientSmoother(SPACE, target, **kwargs)


# ---------------------------------------------------------------------------------------------------- state
#: small ALP-GMM settings so that mixtures are fitted before and after the save
SMALL_GMM = {"bootstrap": 20, "fit_every": 10, "fit_window": 40, "max_components": 3}


def _student_return(theta: np.ndarray, k: int) -> float:
    """A deterministic synthetic student: the return depends on the coefficients and the episode number."""
    c = angles_to_coefficients(theta)
    return float(2000.0 * c[-1] * (1.0 + math.sin(0.7 * k)) / 2.0 - 300.0 * c[0])


@pytest.mark.parametrize("name, kwargs", [
    *[(name, SMALL_GMM if name == "alp_gmm" else {}) for name in TEACHER_NAMES],
    ("sliding_window_ucb", {"window": 20, "signal": "lp"}),  # a full window, trimmed before and after the save
    ("discounted_ucb", {"signal": "lp", "absolute": True, "gamma": 0.9}),
    ("exp3", {"signal": "lp"}),
    ("alp_gmm", {**SMALL_GMM, "absolute": False}),
])
def test_a_restored_teacher_proposes_what_the_uninterrupted_one_does(name: str, kwargs: dict) -> None:
    whole = make_teacher(name, 3, 11, **kwargs)
    for k in range(45):
        theta = whole.propose()
        whole.update(theta, _student_return(theta, k), k % 3 == 0)
    saved = json.loads(json.dumps(whole.state_dict()))
    resumed = make_teacher(name, 3, 99, **kwargs)  # another seed: the generator must come from the state
    resumed.load_state_dict(saved)
    assert resumed.state_dict() == saved
    for k in range(45, 90):
        theta = whole.propose()
        np.testing.assert_array_equal(resumed.propose(), theta)
        whole.update(theta, _student_return(theta, k), k % 3 == 0)
        resumed.update(theta, _student_return(theta, k), k % 3 == 0)
    assert resumed.state_dict() == whole.state_dict()


def _corrupt(state: dict, path: tuple, value: object) -> dict:
    copy = json.loads(json.dumps(state))
    target = copy
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return copy


@pytest.mark.parametrize("path, value, message", [
    (("teacher",), "lp_ucb", "cannot be loaded"),
    (("dims",), 2, "dims"),
    (("config", "exploration"), 1.0, "config"),
    (("rng",), {"state": 1}, "PCG64"),
    (("state", "pulls"), [1] * 26, "26 entries"),
    (("state", "pulls"), [-1] * 27, "outside"),
    (("state", "successes"), [5] * 27, "more successes"),
    (("state", "signal_sums"), ["x"] * 27, "not an array"),
    (("state", "progress", "thetas"), [[0.0, 0.0]], "shape"),
    (("state", "stray"), 1, "state holds"),
    (("state", "proposals"), True, "wrong type"),
])
def test_a_malformed_state_is_refused_and_changes_nothing(path: tuple, value: object, message: str) -> None:
    teacher = make_teacher("reward_ucb", 3, 0)
    for k in range(30):
        theta = teacher.propose()
        teacher.update(theta, _student_return(theta, k), k % 2 == 0)
    before = teacher.state_dict()
    with pytest.raises(ValueError, match=message):
        teacher.load_state_dict(_corrupt(before, path, value))
    assert teacher.state_dict() == before


def test_a_foreign_state_is_refused() -> None:
    teacher = make_teacher("alp_gmm", 3, 0)
    with pytest.raises(ValueError, match="must hold"):
        teacher.load_state_dict({"teacher": "alp_gmm"})
    with pytest.raises(ValueError, match="mapping"):
        teacher.load_state_dict([1, 2])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="config"):
        teacher.load_state_dict(make_teacher("alp_gmm", 3, 0, absolute=False).state_dict())


# ---------------------------------------------------------------------------------------------------- registry
def test_make_teacher_builds_every_teacher_and_refuses_unknowns() -> None:
    assert TEACHER_NAMES == ("none", "random", "reward_ucb", "lp_ucb", "discounted_ucb", "sliding_window_ucb",
                             "exp3", "alp_gmm")
    for name in TEACHER_NAMES:
        teacher = make_teacher(name, 3, 0)
        assert teacher.name == name
        theta = teacher.propose()
        assert theta.shape == (3,) and np.all((theta >= 0.0) & (theta <= HALF_PI))
    assert make_teacher("discounted_ucb", 3, 0, signal="lp", absolute=True).config()["absolute"] is True
    with pytest.raises(ValueError, match="unknown teacher 'oracle'"):
        make_teacher("oracle", 3, 0)
    with pytest.raises(ValueError, match=r"takes no argument\(s\) \['gamma'\]"):
        make_teacher("lp_ucb", 3, 0, gamma=0.9)


@pytest.mark.parametrize("name, kwargs", [("exp3", {"signal": "success"}), ("discounted_ucb", {"gamma": 0.0}),
                                          ("discounted_ucb", {"absolute": True}), ("sliding_window_ucb",
                                                                                    {"window": 0}),
                                          ("reward_ucb", {"epsilon": 1.5}), ("alp_gmm", {"max_components": 1}),
                                          ("reward_ucb", {"return_range": (100.0, 2000.0)})])
def test_bad_teacher_arguments_are_refused(name: str, kwargs: dict) -> None:
    with pytest.raises(ValueError):
        make_teacher(name, 3, 0, **kwargs)


@pytest.mark.parametrize("theta, ret, success, message", [
    ([0.0, 0.0], 0.0, False, "3 angles"), ([0.0, 0.0, 2.0], 0.0, False, "pi/2"),
    ([0.0, 0.0, 0.0], float("nan"), False, "finite"), ([0.0, 0.0, 0.0], 0.0, 1, "bool")])
def test_bad_updates_are_refused(theta: list, ret: float, success: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_teacher("random", 3, 0).update(np.array(theta), ret, success)  # type: ignore[arg-type]
