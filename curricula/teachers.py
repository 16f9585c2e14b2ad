"""Teachers of the automatic curriculum: they choose the angles ``theta`` of the reward's importance coefficients.

One interface (:class:`Teacher`): ``propose()`` gives the angles for one env copy's next episode, ``update(theta,
episode_return, success)`` reports how that episode went, ``state_dict()`` / ``load_state_dict()`` save and restore
the teacher exactly (its random generator included), as JSON-ready data that goes into the run's checkpoint.

The teachers, after the seed's (thesis §5.4.3) and the teams' code, plus two non-stationary bandits:

- ``none`` (:class:`FixedTeacher`): always the same angles, by default the target corner (the last feature alone);
- ``random`` (:class:`RandomTeacher`): uniform in the box;
- ``reward_ucb`` / ``lp_ucb`` (:class:`RewardUCB`, :class:`LPUCB`): UCB1 on the arms of
  :func:`curricula.coefficients.angle_grid`, rewarded with the normalised return or its learning progress;
- ``discounted_ucb`` / ``sliding_window_ucb`` (:class:`DiscountedUCB`, :class:`SlidingWindowUCB`): UCB that
  forgets old pulls (Garivier & Moulines 2011), for the teacher's non-stationary bandit;
- ``exp3`` (:class:`EXP3`): the adversarial bandit of Auer et al. 2002, with the Exp3.S share of weight;
- ``alp_gmm`` (:class:`ALPGMM`): Gaussian mixtures over (theta, learning progress) (Portelas et al. 2019).

Returns are normalised before a teacher sees them, as in the teams' code: linearly from [-300, 2000] (the hit
task's large penalty and its goal reward) onto [0, 1] for the bandits, and by a signed log for ALP-GMM.

Learning progress (thesis Definition 5.3) is the normalised return of an episode minus that of the episode played
at the nearest earlier theta (see :class:`LearningProgress`). Several env copies may share one teacher: each
``update`` names the theta it reports on, and a bandit credits the arm of that theta, whatever was proposed since.

:class:`CoefficientSmoother` softens the changes of coefficients per env copy (the thesis' remedy for the
distribution shift); :func:`make_teacher` builds a teacher by name.
"""

from __future__ import annotations

import inspect
import math
import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar, Literal

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_limits

from curricula.coefficients import (
    ANGLE_MAX,
    VALUES_PER_ANGLE,
    CoefficientSpace,
    angle_grid,
    check_angles,
    mix_coefficients,
    rotate_toward,
    unit_coefficients,
)

#: the teams' return bounds: the hit environment's large penalty and its goal reward
RETURN_RANGE = (-300.0, 2000.0)
#: the teams' UCB (SMPyBandits ``UCB``, i.e. UCB1): index = mean + sqrt(EXPLORATION * ln t / n)
EXPLORATION = 2.0
#: the teams' LP-UCB: its first pulls are random, then a random arm with this probability
RANDOM_PULLS = 10
EPSILON = 0.1
#: the teams' learning progress: 0 until the history holds more than this many episodes
LP_MIN_HISTORY = 5
#: forgetting of the non-stationary UCBs: a discount of 0.999 remembers about 1000 updates, the window as many:
#: ~37 pulls of each of 27 arms, about what UCB1 needs to tell arms 0.2 apart (2 ln n / 0.2^2 ~ 35 pulls)
DISCOUNT = 0.999
WINDOW = 1000
#: Exp3's exploration share (Auer et al. 2002 take gamma ~ sqrt(K ln K / ((e - 1) T)): 0.07 for 27 arms, 1e4 pulls)
EXP3_GAMMA = 0.1
#: Exp3.S's share of weight passed to every arm at each update (0 is plain Exp3), ~1 / the expected number of pulls
EXP3_SHARE = 1e-3
#: ALP-GMM: the teams refit every 10 episodes, k = 2..10 by AIC, 20 % random proposals (Portelas et al. 2019 too);
#: Portelas et al. fit on the last 250 episodes after 250 random ones
FIT_EVERY = 10
FIT_WINDOW = 250
BOOTSTRAP = 250
MAX_COMPONENTS = 10
RANDOM_FRACTION = 0.2

Signal = Literal["reward", "lp"]
SIGNALS = ("reward", "lp")


# ---------------------------------------------------------------------------------------------------- normalisation
def normalise_linear(episode_return: float, return_range: tuple[float, float] = RETURN_RANGE) -> float:
    """The return mapped linearly from ``return_range`` onto [0, 1], clipped (the teams' ``linear``)."""
    low, high = return_range
    return min(max((float(episode_return) - low) / (high - low), 0.0), 1.0)


def normalise_signed_log(episode_return: float, return_range: tuple[float, float] = RETURN_RANGE) -> float:
    """The signed log1p of the return mapped linearly from [-ln |low|, ln high] onto [0, 1], clipped (the teams'
    ``log``): it spreads the dense features' small returns, which the linear map squeezes near the bottom."""
    low, high = return_range
    value = math.copysign(math.log1p(abs(float(episode_return))), float(episode_return))
    lo, hi = -math.log(abs(low)), math.log(high)
    return min(max((value - lo) / (hi - lo), 0.0), 1.0)


def _check_return_range(return_range: Sequence[float]) -> tuple[float, float]:
    if not isinstance(return_range, Sequence) or len(return_range) != 2:
        raise ValueError(f"return_range must be (low, high), got {return_range!r}")
    low, high = _check_number(return_range[0], "return_range"), _check_number(return_range[1], "return_range")
    if not low < 0.0 < high:
        raise ValueError(f"return_range must be finite with low < 0 < high, got {return_range!r}")
    return low, high


def _check_number(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating) \
            or not math.isfinite(float(value)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _check_fraction(value: float, name: str, *, open_low: bool = False) -> float:
    v = _check_number(value, name)
    if v < 0.0 or v > 1.0 or (open_low and v == 0.0):
        bound = "(0, 1]" if open_low else "[0, 1]"
        raise ValueError(f"{name} must lie in {bound}, got {value!r}")
    return v


def _check_count(value: int, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


# ---------------------------------------------------------------------------------------------------- state helpers
def _field(state: Mapping[str, Any], key: str, kind: type | tuple[type, ...]) -> Any:
    if key not in state:
        raise ValueError(f"teacher state lacks {key!r}")
    value = state[key]
    if isinstance(value, bool) and bool not in (kind if isinstance(kind, tuple) else (kind,)):
        raise ValueError(f"teacher state {key!r} has the wrong type: {value!r}")
    if not isinstance(value, kind):
        raise ValueError(f"teacher state {key!r} has the wrong type: {type(value).__name__}")
    return value


def _float_array(value: Any, key: str, shape: tuple[int | None, ...]) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"teacher state {key!r} is not an array of numbers") from None
    if array.size == 0 and all(s is None or s == 0 for s in shape[:1]):
        array = array.reshape((0, *[s or 0 for s in shape[1:]]))
    if array.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, array.shape, strict=True)):
        raise ValueError(f"teacher state {key!r} has shape {array.shape}, expected {shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"teacher state {key!r} holds non-finite numbers")
    return array


def _int_array(value: Any, key: str, length: int, minimum: int, maximum: int) -> np.ndarray:
    if not isinstance(value, list) or not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        raise ValueError(f"teacher state {key!r} must be a list of integers")
    array = np.asarray(value, dtype=np.int64)
    if array.shape != (length,) and length >= 0:
        raise ValueError(f"teacher state {key!r} has {array.shape[0]} entries, expected {length}")
    if array.size and (array.min() < minimum or array.max() > maximum):
        raise ValueError(f"teacher state {key!r} holds values outside [{minimum}, {maximum}]")
    return array


def _generator_state(generator: np.random.Generator) -> dict[str, Any]:
    state = generator.bit_generator.state
    return {"state": int(state["state"]["state"]), "inc": int(state["state"]["inc"]),
            "has_uint32": int(state["has_uint32"]), "uinteger": int(state["uinteger"])}


def _restore_generator(value: Any) -> np.random.Generator:
    if not isinstance(value, Mapping) or set(value) != {"state", "inc", "has_uint32", "uinteger"} \
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in value.values()):
        raise ValueError("teacher state 'rng' must hold the integers state, inc, has_uint32, uinteger (PCG64)")
    bit_generator = np.random.PCG64()
    try:
        bit_generator.state = {"bit_generator": "PCG64", "state": {"state": value["state"], "inc": value["inc"]},
                               "has_uint32": value["has_uint32"], "uinteger": value["uinteger"]}
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f"teacher state 'rng' is not a PCG64 state: {error}") from None
    return np.random.Generator(bit_generator)


# ---------------------------------------------------------------------------------------------------- progress
class LearningProgress:
    """Learning progress (thesis Definition 5.3) of a stream of (theta, normalised return).

    The progress of an episode is its return minus the return of the episode at the nearest earlier theta
    (Euclidean, in angles; among equally near ones the latest, so a repeated arm compares with its previous pull).
    As in the teams' code it is 0 while the history holds ``min_history`` episodes or fewer, and it is signed (their
    choice) unless ``absolute`` (ALP, Portelas et al.'s choice). The whole history is kept (the teams' code keeps
    it too); the nearest search is a linear scan, a few milliseconds per update at 100 000 episodes.
    """

    def __init__(self, dims: int, absolute: bool, min_history: int = LP_MIN_HISTORY) -> None:
        self.dims = _check_count(dims, "dims", 1)
        if not isinstance(absolute, bool):
            raise ValueError(f"absolute must be a bool, got {absolute!r}")
        self.absolute = absolute
        self.min_history = _check_count(min_history, "min_history", 0)
        # the history lives in the first _count rows of buffers that double when full (appending row by row
        # would copy the whole history at every episode)
        self._count = 0
        self._thetas = np.zeros((64, self.dims))
        self._returns = np.zeros(64)

    def __len__(self) -> int:
        return self._count

    @property
    def thetas(self) -> np.ndarray:
        """The angles of every episode so far, shape (episodes, dims) (a copy)."""
        return self._thetas[:self._count].copy()

    @property
    def returns(self) -> np.ndarray:
        """The normalised return of every episode so far (a copy)."""
        return self._returns[:self._count].copy()

    def observe(self, theta: np.ndarray, normalised_return: float) -> float:
        """Add one episode; return its learning progress."""
        theta = check_angles(theta, self.dims)
        normalised_return = _check_number(normalised_return, "normalised_return")
        n = self._count
        progress = 0.0
        if n > self.min_history:
            distances = np.sum((self._thetas[:n] - theta) ** 2, axis=1)
            latest_nearest = n - 1 - int(np.argmin(distances[::-1]))
            progress = float(normalised_return) - float(self._returns[latest_nearest])
        if n == self._returns.shape[0]:
            self._thetas = np.vstack((self._thetas, np.zeros_like(self._thetas)))
            self._returns = np.concatenate((self._returns, np.zeros_like(self._returns)))
        self._thetas[n] = theta
        self._returns[n] = float(normalised_return)
        self._count = n + 1
        return abs(progress) if self.absolute else progress

    def state_dict(self) -> dict[str, Any]:
        """The history, as lists."""
        return {"thetas": self.thetas.tolist(), "returns": self.returns.tolist()}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore the history (ValueError for a malformed one)."""
        if not isinstance(state, Mapping) or set(state) != {"thetas", "returns"}:
            raise ValueError("learning-progress state must hold exactly 'thetas' and 'returns'")
        thetas = _float_array(state["thetas"], "thetas", (None, self.dims))
        returns = _float_array(state["returns"], "returns", (thetas.shape[0],))
        capacity = max(64, thetas.shape[0])
        self._thetas = np.zeros((capacity, self.dims))
        self._returns = np.zeros(capacity)
        self._thetas[:len(returns)], self._returns[:len(returns)] = thetas, returns
        self._count = len(returns)


# ---------------------------------------------------------------------------------------------------- interface
class Teacher(ABC):
    """Chooses angles theta in [0, pi/2]^dims for the episodes of env copies and learns from their returns.

    Args:
        dims: the number of angles (features - 1).
        seed: the seed of the teacher's own random generator (its state is part of :meth:`state_dict`).
    """

    name: ClassVar[str]

    def __init__(self, dims: int, seed: int) -> None:
        self.dims = _check_count(dims, "dims", 1)
        self.seed = _check_count(seed, "seed", 0)
        self._rng = np.random.default_rng(self.seed)

    @abstractmethod
    def propose(self) -> np.ndarray:
        """The angles for one env copy's next episode."""

    def update(self, theta: np.ndarray, episode_return: float, success: bool) -> None:
        """Report one finished episode played with ``theta`` (a theta this teacher proposed)."""
        angles = check_angles(theta, self.dims)
        value = _check_number(episode_return, "episode_return")
        if not isinstance(success, bool | np.bool_):
            raise ValueError(f"success must be a bool, got {success!r}")
        self._update(angles, value, bool(success))

    @abstractmethod
    def _update(self, theta: np.ndarray, episode_return: float, success: bool) -> None:
        """:meth:`update` on checked arguments."""

    def config(self) -> dict[str, Any]:
        """The constructor arguments (besides dims and seed) that shape the teacher; a state saved under another
        configuration is refused on load."""
        return {}

    def _state(self) -> dict[str, Any]:
        """The teacher's own learnt state (JSON-ready)."""
        return {}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`_state` (its keys already checked; ValueError when a value is malformed)."""
        return None  # a teacher without learnt state has nothing to restore

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: the teacher's name, dims, configuration, random generator and its
        learnt state, in plain lists, floats, ints and strings (so ``json.dumps`` takes it)."""
        return {"teacher": self.name, "dims": self.dims, "config": self.config(),
                "rng": _generator_state(self._rng), "state": self._state()}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore a :meth:`state_dict` of a teacher of the same name, dims and configuration; anything else
        (another teacher's state, a missing or malformed field) raises ValueError and changes nothing."""
        if not isinstance(state, Mapping):
            raise ValueError(f"teacher state must be a mapping, got {type(state).__name__}")
        if set(state) != {"teacher", "dims", "config", "rng", "state"}:
            raise ValueError(f"teacher state must hold teacher, dims, config, rng and state, got {sorted(state)}")
        if state["teacher"] != self.name:
            raise ValueError(f"state of teacher {state['teacher']!r} cannot be loaded into {self.name!r}")
        if _field(state, "dims", int) != self.dims:
            raise ValueError(f"state has dims {state['dims']}, this teacher {self.dims}")
        if _field(state, "config", Mapping) != self.config():
            raise ValueError(f"state has config {state['config']}, this teacher {self.config()}")
        rng = _restore_generator(state["rng"])
        learnt = _field(state, "state", Mapping)
        if set(learnt) != set(self._state()):
            raise ValueError(f"the {self.name} teacher's state holds {sorted(self._state())}, got {sorted(learnt)}")
        # every _load_state checks all of its fields before it assigns any, so a refused state changes nothing
        self._load_state(learnt)
        self._rng = rng


class FixedTeacher(Teacher):
    """No teacher: always ``theta`` (default: every angle pi/2, the last feature alone: the target coefficients of
    a space that lists its target feature last)."""

    name = "none"

    def __init__(self, dims: int, seed: int, theta: Sequence[float] | None = None) -> None:
        super().__init__(dims, seed)
        self.theta = check_angles(np.full(self.dims, ANGLE_MAX) if theta is None else np.asarray(theta), self.dims)

    def propose(self) -> np.ndarray:
        return self.theta.copy()

    def _update(self, theta: np.ndarray, episode_return: float, success: bool) -> None:
        return None  # a fixed curriculum learns nothing from the student

    def config(self) -> dict[str, Any]:
        return {"theta": self.theta.tolist()}


class RandomTeacher(Teacher):
    """Uniform angles in [0, pi/2]^dims."""

    name = "random"

    def propose(self) -> np.ndarray:
        return self._rng.uniform(0.0, ANGLE_MAX, self.dims)

    def _update(self, theta: np.ndarray, episode_return: float, success: bool) -> None:
        return None  # uniform sampling ignores the student


# ---------------------------------------------------------------------------------------------------- bandits
class GridBandit(Teacher):
    """A bandit whose arms are the angles of :func:`angle_grid`; the arm's reward is the normalised return
    (``signal="reward"``) or its learning progress (``"lp"``, signed unless ``absolute``).

    Per arm it counts pulls (updates), successes and the summed signal (:attr:`pulls`, :attr:`successes`); an
    update must name one of the arms.
    """

    def __init__(self, dims: int, seed: int, signal: Signal = "reward", absolute: bool = False,
                 values_per_angle: int = VALUES_PER_ANGLE,
                 return_range: tuple[float, float] = RETURN_RANGE) -> None:
        super().__init__(dims, seed)
        if signal not in SIGNALS:
            raise ValueError(f"signal must be one of {SIGNALS}, got {signal!r}")
        if not isinstance(absolute, bool):
            raise ValueError(f"absolute must be a bool, got {absolute!r}")
        if absolute and signal != "lp":
            raise ValueError("absolute applies to the learning-progress signal only (signal='lp')")
        self.signal = signal
        self.absolute = absolute
        self.values_per_angle = _check_count(values_per_angle, "values_per_angle", 2)
        self.return_range = _check_return_range(return_range)
        self.arms = angle_grid(self.dims, self.values_per_angle)
        self.progress = LearningProgress(self.dims, absolute)
        self.pulls = np.zeros(len(self.arms), dtype=np.int64)
        self.successes = np.zeros(len(self.arms), dtype=np.int64)
        self.signal_sums = np.zeros(len(self.arms))
        self.proposals = 0

    def arm_of(self, theta: np.ndarray) -> int:
        """The index of the arm at ``theta`` (ValueError when ``theta`` is no arm)."""
        angles = check_angles(theta, self.dims)
        matches = np.flatnonzero(np.all(np.abs(self.arms - angles) <= 1e-9, axis=1))
        if matches.size != 1:
            raise ValueError(f"theta {np.asarray(theta).tolist()} is not an arm of the {self.name} teacher")
        return int(matches[0])

    def arm_signal(self, theta: np.ndarray, episode_return: float) -> float:
        """The arm reward of one episode (this records the episode in the learning-progress history)."""
        normalised = normalise_linear(episode_return, self.return_range)
        progress = self.progress.observe(theta, normalised)
        return normalised if self.signal == "reward" else progress

    def _argmax(self, index: np.ndarray) -> int:
        best = np.flatnonzero(index == index.max())
        return int(best[0]) if best.size == 1 else int(self._rng.choice(best))

    def propose(self) -> np.ndarray:
        arm = self._choose()
        self.proposals += 1
        return self.arms[arm].copy()

    @abstractmethod
    def _choose(self) -> int:
        """The arm of the next proposal."""

    def _update(self, theta: np.ndarray, episode_return: float, success: bool) -> None:
        arm = self.arm_of(theta)
        value = self.arm_signal(self.arms[arm], episode_return)
        self.pulls[arm] += 1
        self.successes[arm] += int(success)
        self._record(arm, value)

    def _record(self, arm: int, value: float) -> None:
        self.signal_sums[arm] += value

    def config(self) -> dict[str, Any]:
        return {"signal": self.signal, "absolute": self.absolute, "values_per_angle": self.values_per_angle,
                "return_range": list(self.return_range)}

    def _state(self) -> dict[str, Any]:
        return {"progress": self.progress.state_dict(), "pulls": self.pulls.tolist(),
                "successes": self.successes.tolist(), "signal_sums": self.signal_sums.tolist(),
                "proposals": self.proposals}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        k = len(self.arms)
        progress = LearningProgress(self.dims, self.absolute)
        progress.load_state_dict(_field(state, "progress", Mapping))
        pulls = _int_array(state.get("pulls"), "pulls", k, 0, 2**62)
        successes = _int_array(state.get("successes"), "successes", k, 0, 2**62)
        if np.any(successes > pulls):
            raise ValueError("an arm has more successes than pulls")
        signal_sums = _float_array(state.get("signal_sums"), "signal_sums", (k,))
        proposals = _field(state, "proposals", int)
        if proposals < 0:
            raise ValueError("proposals must be >= 0")
        self.progress, self.pulls, self.successes, self.signal_sums = progress, pulls, successes, signal_sums
        self.proposals = proposals


class UCB(GridBandit):
    """UCB1 on the grid arms, as the teams' LP-UCB and Reward-UCB (SMPyBandits ``UCB``): an arm never pulled first,
    then the largest ``mean + sqrt(exploration * ln t / n)`` (t all updates, n the arm's). Like the teams' LP-UCB
    the first ``random_pulls`` proposals are random arms, and after them each one is with probability ``epsilon``.
    """

    name = "ucb"

    def __init__(self, dims: int, seed: int, signal: Signal = "reward", absolute: bool = False,
                 exploration: float = EXPLORATION, random_pulls: int = RANDOM_PULLS, epsilon: float = EPSILON,
                 values_per_angle: int = VALUES_PER_ANGLE,
                 return_range: tuple[float, float] = RETURN_RANGE) -> None:
        super().__init__(dims, seed, signal, absolute, values_per_angle, return_range)
        self.exploration = _check_number(exploration, "exploration")
        if self.exploration < 0.0:
            raise ValueError(f"exploration must be >= 0, got {exploration!r}")
        self.random_pulls = _check_count(random_pulls, "random_pulls", 0)
        self.epsilon = _check_fraction(epsilon, "epsilon")

    def _choose(self) -> int:
        if self.proposals < self.random_pulls or self._rng.random() < self.epsilon:
            return int(self._rng.integers(len(self.arms)))
        return self._argmax(self._index())

    def _index(self) -> np.ndarray:
        counts = self._counts()
        index = np.full(len(self.arms), np.inf)
        seen = counts > 0
        total = float(counts.sum())
        bonus = np.sqrt(self.exploration * math.log(max(total, 1.0)) / counts[seen])
        index[seen] = self._sums()[seen] / counts[seen] + bonus
        return index

    def _counts(self) -> np.ndarray:
        return self.pulls.astype(float)

    def _sums(self) -> np.ndarray:
        return self.signal_sums

    def config(self) -> dict[str, Any]:
        return {**super().config(), "exploration": self.exploration, "random_pulls": self.random_pulls,
                "epsilon": self.epsilon}


class RewardUCB(UCB):
    """The seed's Reward-UCB: :class:`UCB` rewarded with the normalised return."""

    name = "reward_ucb"

    def __init__(self, dims: int, seed: int, exploration: float = EXPLORATION, random_pulls: int = RANDOM_PULLS,
                 epsilon: float = EPSILON, values_per_angle: int = VALUES_PER_ANGLE,
                 return_range: tuple[float, float] = RETURN_RANGE) -> None:
        super().__init__(dims, seed, "reward", False, exploration, random_pulls, epsilon, values_per_angle,
                         return_range)


class LPUCB(UCB):
    """The seed's LP-UCB: :class:`UCB` rewarded with the learning progress (signed as the seed's, or absolute).

    As in the teams' code the arm reward is the progress itself, in [-1, 1] (UCB1's bound assumes [0, 1]; the
    ranking of the arms does not). Progress of normalised returns is small (0.01-0.1 per episode for a student that
    learns) beside the bonus ``sqrt(2 ln t / n)`` (~0.6 after 40 pulls of each of 27 arms), so with the teams'
    ``exploration`` the arms are pulled nearly in turn; a smaller ``exploration`` lets the progress decide sooner.
    """

    name = "lp_ucb"

    def __init__(self, dims: int, seed: int, absolute: bool = False, exploration: float = EXPLORATION,
                 random_pulls: int = RANDOM_PULLS, epsilon: float = EPSILON,
                 values_per_angle: int = VALUES_PER_ANGLE,
                 return_range: tuple[float, float] = RETURN_RANGE) -> None:
        super().__init__(dims, seed, "lp", absolute, exploration, random_pulls, epsilon, values_per_angle,
                         return_range)


class DiscountedUCB(UCB):
    """Discounted UCB (Garivier & Moulines 2011): at every update all counts and sums are multiplied by ``gamma``,
    so a pull ``s`` updates ago weighs ``gamma^s`` (memory ~ 1 / (1 - gamma) updates); index =
    ``discounted mean + sqrt(exploration * ln n / N)`` with N the arm's and n all arms' discounted count."""

    name = "discounted_ucb"

    def __init__(self, dims: int, seed: int, signal: Signal = "reward", absolute: bool = False,
                 gamma: float = DISCOUNT, exploration: float = EXPLORATION, random_pulls: int = RANDOM_PULLS,
                 epsilon: float = EPSILON, values_per_angle: int = VALUES_PER_ANGLE,
                 return_range: tuple[float, float] = RETURN_RANGE) -> None:
        super().__init__(dims, seed, signal, absolute, exploration, random_pulls, epsilon, values_per_angle,
                         return_range)
        self.gamma = _check_fraction(gamma, "gamma", open_low=True)
        self.discounted_counts = np.zeros(len(self.arms))
        self.discounted_sums = np.zeros(len(self.arms))

    def _record(self, arm: int, value: float) -> None:
        super()._record(arm, value)
        self.discounted_counts *= self.gamma
        self.discounted_sums *= self.gamma
        self.discounted_counts[arm] += 1.0
        self.discounted_sums[arm] += value

    def _counts(self) -> np.ndarray:
        return self.discounted_counts

    def _sums(self) -> np.ndarray:
        return self.discounted_sums

    def config(self) -> dict[str, Any]:
        return {**super().config(), "gamma": self.gamma}

    def _state(self) -> dict[str, Any]:
        return {**super()._state(), "discounted_counts": self.discounted_counts.tolist(),
                "discounted_sums": self.discounted_sums.tolist()}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        k = len(self.arms)
        counts = _float_array(state.get("discounted_counts"), "discounted_counts", (k,))
        sums = _float_array(state.get("discounted_sums"), "discounted_sums", (k,))
        if np.any(counts < 0.0):
            raise ValueError("discounted counts must be >= 0")
        super()._load_state({key: v for key, v in state.items() if key not in ("discounted_counts",
                                                                              "discounted_sums")})
        self.discounted_counts, self.discounted_sums = counts, sums


class SlidingWindowUCB(UCB):
    """Sliding-window UCB (Garivier & Moulines 2011): means and counts over the last ``window`` updates only;
    index = ``window mean + sqrt(exploration * ln min(t, window) / N)``, an arm absent from the window first."""

    name = "sliding_window_ucb"

    def __init__(self, dims: int, seed: int, signal: Signal = "reward", absolute: bool = False,
                 window: int = WINDOW, exploration: float = EXPLORATION, random_pulls: int = RANDOM_PULLS,
                 epsilon: float = EPSILON, values_per_angle: int = VALUES_PER_ANGLE,
                 return_range: tuple[float, float] = RETURN_RANGE) -> None:
        super().__init__(dims, seed, signal, absolute, exploration, random_pulls, epsilon, values_per_angle,
                         return_range)
        self.window = _check_count(window, "window", 1)
        self._recent_arms: list[int] = []
        self._recent_values: list[float] = []

    def _record(self, arm: int, value: float) -> None:
        super()._record(arm, value)
        self._recent_arms.append(arm)
        self._recent_values.append(value)
        del self._recent_arms[:-self.window], self._recent_values[:-self.window]

    def _counts(self) -> np.ndarray:
        return np.bincount(self._recent_arms, minlength=len(self.arms)).astype(float)

    def _sums(self) -> np.ndarray:
        # summed afresh from the window (no running sum), so a restored teacher computes bit-identical indices
        return np.bincount(self._recent_arms, weights=self._recent_values, minlength=len(self.arms)).astype(float)

    def config(self) -> dict[str, Any]:
        return {**super().config(), "window": self.window}

    def _state(self) -> dict[str, Any]:
        return {**super()._state(), "recent_arms": list(self._recent_arms), "recent_values": list(self._recent_values)}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        recent = state.get("recent_arms")
        length = len(recent) if isinstance(recent, list) else -1
        if not 0 <= length <= self.window:
            raise ValueError(f"recent_arms must be a list of at most {self.window} arms")
        arms = _int_array(recent, "recent_arms", length, 0, len(self.arms) - 1)
        values = _float_array(state.get("recent_values"), "recent_values", (length,))
        super()._load_state({key: v for key, v in state.items() if key not in ("recent_arms", "recent_values")})
        self._recent_arms, self._recent_values = arms.tolist(), values.tolist()


class EXP3(GridBandit):
    """Exp3 (Auer et al. 2002) on the grid arms, with the Exp3.S weight share for a changing best arm.

    An arm is drawn with ``p = (1 - gamma) w / sum w + gamma / K``; its reward x in [0, 1] (the normalised return,
    or the learning progress mapped from [-1, 1] onto [0, 1], or its absolute value) updates
    ``w_arm *= exp(gamma x / (p_arm K))`` and then every arm gets ``share * e / K`` of the total weight, which
    bounds how far an arm can fall behind and so how long a switch of the best arm takes to follow (``share=0``
    is plain Exp3). With several env copies, ``p_arm`` is the probability at update time.
    """

    name = "exp3"

    def __init__(self, dims: int, seed: int, signal: Signal = "reward", absolute: bool = False,
                 gamma: float = EXP3_GAMMA, share: float = EXP3_SHARE, values_per_angle: int = VALUES_PER_ANGLE,
                 return_range: tuple[float, float] = RETURN_RANGE) -> None:
        super().__init__(dims, seed, signal, absolute, values_per_angle, return_range)
        self.gamma = _check_fraction(gamma, "gamma", open_low=True)
        self.share = _check_fraction(share, "share")
        self.log_weights = np.zeros(len(self.arms))

    def probabilities(self) -> np.ndarray:
        """The current probability of each arm."""
        weights = np.exp(self.log_weights - self.log_weights.max())
        return (1.0 - self.gamma) * weights / weights.sum() + self.gamma / len(self.arms)

    def _choose(self) -> int:
        return int(self._rng.choice(len(self.arms), p=self.probabilities()))

    def _record(self, arm: int, value: float) -> None:
        super()._record(arm, value)
        k = len(self.arms)
        reward = (value + 1.0) / 2.0 if self.signal == "lp" and not self.absolute else value
        reward = min(max(reward, 0.0), 1.0)
        log_total = float(np.logaddexp.reduce(self.log_weights))
        self.log_weights[arm] += self.gamma * reward / (self.probabilities()[arm] * k)
        if self.share > 0.0:
            self.log_weights = np.logaddexp(self.log_weights, math.log(self.share * math.e / k) + log_total)
        self.log_weights -= self.log_weights.max()  # only ratios matter; this keeps the exponents bounded

    def config(self) -> dict[str, Any]:
        return {**super().config(), "gamma": self.gamma, "share": self.share}

    def _state(self) -> dict[str, Any]:
        return {**super()._state(), "log_weights": self.log_weights.tolist()}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        log_weights = _float_array(state.get("log_weights"), "log_weights", (len(self.arms),))
        super()._load_state({key: v for key, v in state.items() if key != "log_weights"})
        self.log_weights = log_weights


# ---------------------------------------------------------------------------------------------------- ALP-GMM
class ALPGMM(Teacher):
    """ALP-GMM (Portelas et al. 2019) on continuous angles, as the teams' LP-GMM.

    Every episode adds (theta, ALP) to a history, ALP being the learning progress of the signed-log-normalised
    return (absolute by default, as Portelas et al.; ``absolute=False`` is the teams' signed LP). Proposals are
    uniform until ``bootstrap`` episodes were reported; from then on, at every multiple of ``fit_every`` episodes,
    Gaussian mixtures with k = 2..``max_components`` components (full covariance, k-means++ start, seeded from the
    teacher's generator) are fitted to the last ``fit_window`` (theta, ALP) points and the one of least AIC is
    kept. A proposal is uniform with probability ``random_fraction``; otherwise a
    component is drawn in proportion to its mean ALP (shifted to be >= 0; uniformly if all are 0), a point is
    drawn from it and its angles are clipped to the box.
    """

    name = "alp_gmm"

    def __init__(self, dims: int, seed: int, absolute: bool = True, fit_every: int = FIT_EVERY,
                 fit_window: int = FIT_WINDOW, bootstrap: int = BOOTSTRAP, max_components: int = MAX_COMPONENTS,
                 random_fraction: float = RANDOM_FRACTION,
                 return_range: tuple[float, float] = RETURN_RANGE) -> None:
        super().__init__(dims, seed)
        if not isinstance(absolute, bool):
            raise ValueError(f"absolute must be a bool, got {absolute!r}")
        self.absolute = absolute
        self.fit_every = _check_count(fit_every, "fit_every", 1)
        self.max_components = _check_count(max_components, "max_components", 2)
        self.fit_window = _check_count(fit_window, "fit_window", 2)
        self.bootstrap = _check_count(bootstrap, "bootstrap", 2)
        self.random_fraction = _check_fraction(random_fraction, "random_fraction")
        self.return_range = _check_return_range(return_range)
        self.progress = LearningProgress(self.dims, absolute)
        self.alps = np.zeros(0)
        self.weights: np.ndarray | None = None  # the kept mixture: weights (k,), means (k, dims + 1), covariances
        self.means: np.ndarray | None = None
        self.covariances: np.ndarray | None = None

    def propose(self) -> np.ndarray:
        if self.weights is None or self._rng.random() < self.random_fraction:
            return self._rng.uniform(0.0, ANGLE_MAX, self.dims)
        assert self.means is not None and self.covariances is not None
        alp_means = self.means[:, -1]
        shifted = alp_means - min(0.0, float(alp_means.min()))
        total = float(shifted.sum())
        chances = shifted / total if total > 0.0 else np.full(len(shifted), 1.0 / len(shifted))
        component = int(self._rng.choice(len(chances), p=chances))
        point = self._rng.multivariate_normal(self.means[component], self.covariances[component])
        return np.clip(point[:-1], 0.0, ANGLE_MAX)

    def _update(self, theta: np.ndarray, episode_return: float, success: bool) -> None:
        alp = self.progress.observe(theta, normalise_signed_log(episode_return, self.return_range))
        self.alps = np.append(self.alps, alp)
        episodes = len(self.alps)
        if episodes >= self.bootstrap and episodes % self.fit_every == 0:
            self._fit()

    def _fit(self) -> None:
        data = np.column_stack((self.progress.thetas, self.alps))[-self.fit_window:]
        best: GaussianMixture | None = None
        best_aic = math.inf
        for k in range(2, min(self.max_components, len(data)) + 1):
            mixture = GaussianMixture(k, covariance_type="full", init_params="k-means++",
                                      random_state=int(self._rng.integers(2**31)))
            # one BLAS thread: the matrices are (dims + 1)-square, and next to training runs more threads only
            # contend (the fits of the ALP-GMM test took 7 s instead of 0.5 s on two busy cores)
            with warnings.catch_warnings(), threadpool_limits(limits=1):
                # a mixture whose EM stopped early, or with fewer distinct points than components, is still a
                # usable (if worse-scoring) candidate: AIC decides, the warning would only repeat every fit
                warnings.simplefilter("ignore", ConvergenceWarning)
                mixture.fit(data)
                aic = float(mixture.aic(data))
            if aic < best_aic:
                best, best_aic = mixture, aic
        assert best is not None
        self.weights = np.asarray(best.weights_, dtype=float)
        self.means = np.asarray(best.means_, dtype=float)
        self.covariances = np.asarray(best.covariances_, dtype=float)

    def config(self) -> dict[str, Any]:
        return {"absolute": self.absolute, "fit_every": self.fit_every, "fit_window": self.fit_window,
                "bootstrap": self.bootstrap, "max_components": self.max_components,
                "random_fraction": self.random_fraction, "return_range": list(self.return_range)}

    def _state(self) -> dict[str, Any]:
        mixture = None if self.weights is None else {
            "weights": self.weights.tolist(), "means": self.means.tolist(),  # type: ignore[union-attr]
            "covariances": self.covariances.tolist()}  # type: ignore[union-attr]
        return {"progress": self.progress.state_dict(), "alps": self.alps.tolist(), "mixture": mixture}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        if set(state) != {"progress", "alps", "mixture"}:
            raise ValueError(f"ALP-GMM state must hold progress, alps and mixture, got {sorted(state)}")
        progress = LearningProgress(self.dims, self.absolute)
        progress.load_state_dict(_field(state, "progress", Mapping))
        alps = _float_array(state["alps"], "alps", (len(progress),))
        mixture = state["mixture"]
        weights = means = covariances = None
        if mixture is not None:
            if not isinstance(mixture, Mapping) or set(mixture) != {"weights", "means", "covariances"}:
                raise ValueError("the mixture must hold weights, means and covariances")
            weights = _float_array(mixture["weights"], "weights", (None,))
            k, n = len(weights), self.dims + 1
            means = _float_array(mixture["means"], "means", (k, n))
            covariances = _float_array(mixture["covariances"], "covariances", (k, n, n))
        self.progress, self.alps = progress, alps
        self.weights, self.means, self.covariances = weights, means, covariances


# ---------------------------------------------------------------------------------------------------- smoothing
class CoefficientSmoother:
    """Softens the changes of coefficients that a teacher makes, the thesis' remedy for the shift of the task
    distribution at every new C (its §6.2 discussion and §7: "more gradual adjustments to the importance
    coefficients").

    :meth:`smooth` takes one env copy's new proposal and returns the coefficients that copy should play; the
    smoother keeps each copy's last returned coefficients (its per-copy state, in :meth:`state_dict`). Two options,
    at least one given; together the mix comes first:

    - ``mix`` alpha in [0, 1): the proposal becomes ``(1 - alpha) c_proposal + alpha c_target`` (renormalised),
      so every episode keeps a share of the target task;
    - ``episodes`` K >= 1: the copy's coefficients turn toward the proposal by at most (pi/2) / K radians per call
      along the great circle (the renormalised straight line between them); any two non-negative unit vectors are
      at most pi/2 apart, so a proposal that stays is reached within K episodes. A copy's first call plays the
      (mixed) proposal.

    The teacher is still told the theta it proposed: the played coefficients are the smoother's business.
    """

    def __init__(self, space: CoefficientSpace, target: Mapping[str, float], episodes: int | None = None,
                 mix: float | None = None) -> None:
        if episodes is None and mix is None:
            raise ValueError("a smoother needs episodes or mix (or both)")
        if episodes is not None:
            _check_count(episodes, "episodes", 1)
        if mix is not None and (isinstance(mix, bool) or not isinstance(mix, int | float)
                                or not 0.0 <= float(mix) < 1.0):
            raise ValueError(f"mix must lie in [0, 1), got {mix!r}")
        self.space = space
        self.target = unit_coefficients(self._vector(target, "target"), len(space.features), "target")
        self.episodes = None if episodes is None else int(episodes)
        self.mix = None if mix is None else float(mix)
        self._current: dict[int, np.ndarray] = {}

    def _vector(self, coefficients: Mapping[str, float], what: str) -> np.ndarray:
        unknown = sorted(set(coefficients) - set(self.space.features))
        if unknown:
            raise ValueError(f"{what} names unknown feature(s) {unknown}; the space has {list(self.space.features)}")
        return np.array([float(coefficients.get(name, 0.0)) for name in self.space.features])

    def smooth(self, copy: int, coefficients: Mapping[str, float]) -> dict[str, float]:
        """The coefficients (feature -> value, unit norm) for ``copy``'s next episode, given the teacher's proposal
        ``coefficients`` for it (features not named get 0)."""
        copy = _check_count(copy, "copy", 0)
        d = len(self.space.features)
        proposal = unit_coefficients(self._vector(coefficients, "the proposal"), d, "the proposal")
        if self.mix:
            proposal = mix_coefficients(proposal, self.target, self.mix)
        if self.episodes is not None and copy in self._current:
            proposal = rotate_toward(self._current[copy], proposal, ANGLE_MAX / self.episodes)
        self._current[copy] = proposal
        return {name: float(v) for name, v in zip(self.space.features, proposal, strict=True)}

    def state_dict(self) -> dict[str, Any]:
        """The options and each copy's last coefficients (JSON-ready: copies as decimal strings)."""
        return {"features": list(self.space.features), "episodes": self.episodes, "mix": self.mix,
                "target": self.target.tolist(),
                "current": {str(copy): c.tolist() for copy, c in sorted(self._current.items())}}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict` of a smoother with the same features and options (ValueError otherwise)."""
        mine = self.state_dict()
        if not isinstance(state, Mapping) or set(state) != set(mine):
            raise ValueError(f"smoother state must hold {sorted(mine)}")
        for key in ("features", "episodes", "mix", "target"):
            if state[key] != mine[key]:
                raise ValueError(f"smoother state has {key} {state[key]!r}, this smoother {mine[key]!r}")
        current = state["current"]
        if not isinstance(current, Mapping) or not all(isinstance(k, str) and k.isdigit() for k in current):
            raise ValueError("smoother state 'current' must map copy numbers (decimal strings) to coefficients")
        restored = {}
        for key, value in current.items():
            c = _float_array(value, f"current[{key}]", (len(self.space.features),))
            if np.any(c < 0.0) or abs(float(np.linalg.norm(c)) - 1.0) > 1e-9:
                raise ValueError(f"smoother state current[{key}] is not a non-negative unit vector")
            restored[int(key)] = c
        self._current = restored


# ---------------------------------------------------------------------------------------------------- registry
TEACHERS: dict[str, type[Teacher]] = {
    cls.name: cls for cls in (FixedTeacher, RandomTeacher, RewardUCB, LPUCB, DiscountedUCB, SlidingWindowUCB, EXP3,
                              ALPGMM)
}
#: the names :func:`make_teacher` takes
TEACHER_NAMES = tuple(TEACHERS)


def make_teacher(name: str, dims: int, seed: int, **kwargs: Any) -> Teacher:
    """The teacher called ``name`` (one of :data:`TEACHER_NAMES`) over ``dims`` angles, seeded with ``seed``;
    ``kwargs`` are its constructor's other arguments. An unknown name or argument raises ValueError."""
    if name not in TEACHERS:
        raise ValueError(f"unknown teacher {name!r}; the teachers are {list(TEACHER_NAMES)}")
    teacher_class = TEACHERS[name]
    allowed = [p for p in inspect.signature(teacher_class).parameters if p not in ("dims", "seed")]
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise ValueError(f"teacher {name!r} takes no argument(s) {unknown}; it takes {allowed}")
    return teacher_class(dims, seed, **kwargs)
