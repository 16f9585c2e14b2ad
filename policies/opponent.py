"""The opponent tracker: the history of the opponent's observed mallet and a short look-ahead of where it will be
(the hit skill times its shot against it)."""

from __future__ import annotations

import numpy as np


class OpponentTracker:
    """History of the opponent's observed EE (x, y) and a periodic fit of its y for a short look-ahead.

    ``predict(dt)`` fits y(t) = c + a cos(w t) + b sin(w t) over the last ``window`` samples for w on a grid and
    keeps the best fit; when the fit is poor (RMS residual > ``fit_tolerance``) or there is too little history, it
    extrapolates the last velocity for at most 0.3 s. x is the recent mean (an opponent guarding its goal), or with
    ``fit_x`` fitted the same way when that fit is good.
    """

    OMEGAS = np.linspace(1.0, 6.0, 21)

    def __init__(self, window: int = 40, fit_tolerance: float = 0.005, fit_x: bool = True,
                 min_samples: int = 20) -> None:
        #: samples needed before a fit is tried (at 50 Hz: 0.4 s)
        self.min_samples = min_samples
        #: fit x the same way (an opponent that also moves along the table); else x is the recent mean
        self.fit_x = fit_x
        self.window = window
        self.fit_tolerance = fit_tolerance
        #: [s] age of the observations: predictions are made this much further ahead
        self.latency = 0.0
        #: least-squares operators by window sample times (kept across resets: they depend on the times only)
        self._design_cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self.reset()

    def reset(self) -> None:
        self.t: list[float] = []
        self.xy: list[np.ndarray] = []
        self._fit: tuple | None = None
        self._fit_x_cache: tuple | None = None
        self._recent: tuple | None = None

    def update(self, t: float, xy: np.ndarray | None) -> None:
        if xy is None or not np.isfinite(xy).all():
            return
        self.t.append(float(t))
        self.xy.append(np.asarray(xy, dtype=float)[:2].copy())
        if len(self.t) > self.window:
            del self.t[0], self.xy[0]
        self._fit = None
        self._fit_x_cache = None
        self._recent = None

    @property
    def known(self) -> bool:
        return bool(self.t)

    @property
    def reliable(self) -> bool:
        """The periodic fit explains the recent history (``predict`` is more than an extrapolation)."""
        w, rms, _ = self._fit_y()
        return w is not None and rms < self.fit_tolerance

    def _fit_y(self) -> tuple:
        if self._fit is None:
            self._fit, self._fit_x_cache = self._periodic_fits()
        return self._fit

    def _fit_x(self) -> tuple:
        if self._fit_x_cache is None:
            self._fit, self._fit_x_cache = self._periodic_fits()
        return self._fit_x_cache

    def _designs(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (k, n, 3) designs [1, cos wt, sin wt] for all frequencies and their lightly damped least-squares
        operators (k, 3, n), cached by sample times: the agent samples every control step, so the relative times of
        a full window repeat and the operators are computed once."""
        key = np.round(t, 9).tobytes()
        cached = self._design_cache.get(key)
        if cached is None:
            wt = self.OMEGAS[:, None] * t[None, :]
            A = np.stack([np.ones_like(wt), np.cos(wt), np.sin(wt)], axis=2)
            AtA = np.einsum("kni,knj->kij", A, A) + 1e-9 * np.eye(3)
            cached = (A, np.linalg.solve(AtA, A.transpose(0, 2, 1)))
            if len(self._design_cache) > 64:
                self._design_cache.clear()
            self._design_cache[key] = cached
        return cached

    def _periodic_fits(self) -> tuple[tuple, tuple]:
        """For y and x: (w, rms, coef) of the best fit c + a cos(w t) + b sin(w t) over the grid OMEGAS (all
        frequencies and both coordinates in one batched least-squares solve)."""
        none: tuple = (None, np.inf, None)
        if len(self.t) < self.min_samples:
            return none, none
        t = np.asarray(self.t) - self.t[-1]
        values = np.asarray(self.xy)  # (n, 2)
        A, op = self._designs(t)
        coef = op @ values  # (k, 3, 2)
        rms = np.sqrt(np.mean((A @ coef - values) ** 2, axis=1))  # (k, 2)
        fits = []
        for axis in (1, 0):
            k = int(np.argmin(rms[:, axis]))
            fits.append((float(self.OMEGAS[k]), float(rms[k, axis]), coef[k, :, axis]))
        return fits[0], fits[1]

    def _recent_motion(self) -> tuple:
        """(mean x of the last 10 samples, last y, last y velocity), cached until the next sample."""
        if self._recent is None:
            xy = np.asarray(self.xy)
            vy = 0.0
            if len(self.t) >= 2:
                vy = float((xy[-1, 1] - xy[-2, 1]) / max(self.t[-1] - self.t[-2], 1e-3))
            self._recent = (float(xy[-10:, 0].mean()), float(xy[-1, 1]), vy)
        return self._recent

    def predict(self, dt: float) -> np.ndarray:
        """Opponent (x, y) ``dt`` seconds after the last sample."""
        return self.predict_many(np.array([dt]))[0]

    def predict_many(self, dts: np.ndarray) -> np.ndarray:
        """Opponent (x, y) at each of ``dts`` (s after the last sample, plus ``latency``), shape (k, 2)."""
        dts = np.asarray(dts, dtype=float) + self.latency
        x, y_last, vy = self._recent_motion()
        w, rms, coef = self._fit_y()
        out = np.empty((len(dts), 2))
        out[:, 0] = x
        if self.fit_x:
            wx, rms_x, cx = self._fit_x()
            if wx is not None and rms_x < self.fit_tolerance:
                out[:, 0] = cx[0] + cx[1] * np.cos(wx * dts) + cx[2] * np.sin(wx * dts)
        if w is not None and rms < self.fit_tolerance:
            out[:, 1] = coef[0] + coef[1] * np.cos(w * dts) + coef[2] * np.sin(w * dts)
        else:
            out[:, 1] = y_last + vy * np.minimum(dts, 0.3)
        return out

