"""How many control steps the observation lags behind the agent's own commands.

A tracking system reports the state late (the ``noisy`` profile delays the whole observation by one 20 ms step);
the puck filter compensates a known delay (``latency_steps``), but an agent does not know the delay of the arena it
plays in. It can measure it: its own joints follow its commands closely (PD with inverse-dynamics feed-forward:
within about 3 mrad of the commanded position at the end of the step), so while the arm moves the observed joint
positions match the command of ``delay`` steps ago far better than any other (in the arena: 2.8 mrad RMS at the
right lag against 18-25 mrad one step off).
"""

from __future__ import annotations

from collections import deque

import numpy as np


class ObservationDelayEstimator:
    """Compares each observed joint position with the last ``max_delay + 1`` commanded ones while the commands move
    (by more than ``min_motion`` rad in a step); after ``min_samples`` such steps, the lag whose RMS error is below
    ``ratio`` times every other lag's is the estimate (None until then)."""

    def __init__(self, max_delay: int = 3, min_motion: float = 0.005, min_samples: int = 10,
                 ratio: float = 0.5) -> None:
        if max_delay < 0 or min_samples < 1 or not 0.0 < ratio < 1.0:
            raise ValueError("max_delay >= 0, min_samples >= 1 and 0 < ratio < 1 required")
        self.max_delay = max_delay
        self.min_motion = min_motion
        self.min_samples = min_samples
        self.ratio = ratio
        self.reset()

    def reset(self) -> None:
        """Forget the commands and the evidence (a new episode; the agent keeps the delay found so far)."""
        self._commands: deque[np.ndarray] = deque(maxlen=self.max_delay + 2)
        self._sse = np.zeros(self.max_delay + 1)
        self.samples = 0

    @property
    def estimate(self) -> int | None:
        if self.samples < self.min_samples:
            return None
        order = np.argsort(self._sse)
        best, second = float(self._sse[order[0]]), float(self._sse[order[1]]) if len(order) > 1 else np.inf
        return int(order[0]) if best < self.ratio**2 * second else None

    def observe(self, q_observed: np.ndarray) -> int | None:
        """The observed joint positions of this step (before the command is computed); returns the estimate."""
        c = self._commands
        q = np.asarray(q_observed, dtype=float)
        if not np.isfinite(q).all():  # a broken observation is no evidence
            return self.estimate
        if len(c) == c.maxlen and float(np.abs(c[-1] - c[-2]).max()) > self.min_motion:
            for lag in range(self.max_delay + 1):
                self._sse[lag] += float(np.sum((q - c[-1 - lag]) ** 2))
            self.samples += 1
        return self.estimate

    def record_command(self, q_command: np.ndarray) -> None:
        """The joint positions commanded this step (the first row of the (2, n) command)."""
        self._commands.append(np.array(q_command, dtype=float))
