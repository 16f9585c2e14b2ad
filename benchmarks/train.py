"""Benchmark of the training step budget: env steps/s, updates/s and wall time per 100k env steps.

Three tables, all on the defend training env (ATACOM, learning observation) and one torch thread:

- **variants** of SB3 SAC (network size, batch, update ratio = gradient_steps / (train_freq x n_envs), n_envs):
  ``updates/s`` (``model.train`` on a replay buffer of random transitions), ``learn steps/s`` (SB3's ``learn`` end
  to end: env, policy, updates, after ``learning_starts``) and ``s per 100k`` (100,000 env steps at that rate);
- **learners** at the from-scratch recipe's sizes ([128, 128], batch 256, one update every 2 env steps): SB3 SAC,
  sb3-contrib TQC, and the JAX learners of the SBX package (SAC, TQC, CrossQ) where ``sbx`` is installed
  (``pip install -e '.[jax]'``; skipped otherwise, and said so): the same two rates;
- **env copies**: env steps/s under random actions of 1 env in this process, and of 1 and 2 env copies in
  subprocesses (SB3's ``SubprocVecEnv``), the sum over the copies.

    .venv/bin/python benchmarks/train.py [--variants default,chosen] [--learners SAC,TQC] [--update-seconds 15]
                                         [--learn-steps 3000] [--threads 1] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path[0] = str(Path(__file__).resolve().parents[1])

import numpy as np  # noqa: E402
import torch  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv  # noqa: E402

from curricula.wrappers import make_training_env  # noqa: E402

#: name -> (net_arch, batch_size, train_freq, gradient_steps, n_envs)
VARIANTS: dict[str, tuple[list[int], int, int, int, int]] = {
    "default": ([256, 256], 256, 1, 1, 1),  # SB3's SAC defaults
    "256-b256-r0.5": ([256, 256], 256, 2, 1, 1),
    "256-b256-r0.25-4envs": ([256, 256], 256, 1, 1, 4),
    "128-b256": ([128, 128], 256, 1, 1, 1),
    "128-b128": ([128, 128], 128, 1, 1, 1),
    "128-b256-r0.5": ([128, 128], 256, 2, 1, 1),
    "64-b256": ([64, 64], 256, 1, 1, 1),
}
LEARNING_STARTS = 1000
#: the learners table's sizes: the from-scratch recipes' (curricula/configs/scratch/)
LEARNER_NET, LEARNER_BATCH, LEARNER_TRAIN_FREQ = [128, 128], 256, 2
#: learner name (a training config's algorithm, but CrossQ: its actor has batch norm, which checkpoints cannot hold)
#: -> (package, class name); the sbx ones are the optional JAX extra
LEARNERS: dict[str, tuple[str, str]] = {
    "SAC": ("stable_baselines3", "SAC"),
    "TQC": ("sb3_contrib", "TQC"),
    "SBX_SAC": ("sbx", "SAC"),
    "SBX_TQC": ("sbx", "TQC"),
    "SBX_CrossQ": ("sbx", "CrossQ"),
}


def _defend_env() -> object:
    """The defend training env every table measures (the reward scale does not change a step's cost)."""
    return make_training_env("defend", {"robot": "iiwa14"}, reward_scale=0.001)


def learner_class(name: str) -> type | None:
    """The class of a LEARNERS entry, or None where its package is not installed."""
    package, cls = LEARNERS[name]
    try:
        module = __import__(package, fromlist=[cls])
    except ImportError:
        return None
    return getattr(module, cls)


def _learner_model(name: str, seed: int) -> object:
    cls = learner_class(name)
    vec = DummyVecEnv([_defend_env])
    # CrossQ has no target network and its own default batch norm; the sizes are the recipe's for all
    return cls("MlpPolicy", vec, seed=seed, batch_size=LEARNER_BATCH, train_freq=LEARNER_TRAIN_FREQ,
               learning_starts=LEARNING_STARTS, buffer_size=200_000, policy_kwargs={"net_arch": LEARNER_NET},
               **({"device": "cpu"} if LEARNERS[name][0] != "sbx" else {}))


def subprocess_env_rate(copies: int, steps: int, seed: int) -> float:
    """Env steps/s (summed over the copies) of ``copies`` defend training envs in subprocesses, random actions."""
    vec: VecEnv = SubprocVecEnv([_defend_env] * copies, start_method="spawn")
    try:
        vec.seed(seed)
        vec.reset()
        rng = np.random.default_rng(seed)
        low, high = vec.action_space.low, vec.action_space.high
        rounds = max(1, steps // copies)
        t0 = time.perf_counter()
        for _ in range(rounds):
            vec.step(rng.uniform(low, high, size=(copies, *low.shape)))  # auto-resets finished copies
        return rounds * copies / (time.perf_counter() - t0)
    finally:
        vec.close()


def env_rate(steps: int, seed: int) -> float:
    """Env steps/s of the defend training env (ATACOM, learning observation) under random actions."""
    env = _defend_env()
    env.reset(seed=seed)
    env.action_space.seed(seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def _model(variant: str, seed: int) -> SAC:
    net, batch, train_freq, gradient_steps, n_envs = VARIANTS[variant]
    vec = DummyVecEnv([_defend_env] * n_envs)
    return SAC("MlpPolicy", vec, seed=seed, device="cpu", batch_size=batch, train_freq=train_freq,
               gradient_steps=gradient_steps, learning_starts=LEARNING_STARTS, buffer_size=200_000,
               policy_kwargs={"net_arch": net})


def update_rate(variant: str, seconds: float, seed: int) -> float:
    """SAC gradient updates/s of a variant (replay buffer of LEARNING_STARTS random steps)."""
    return _update_rate(_model(variant, seed), seconds)


def _update_rate(model: object, seconds: float) -> float:
    model.learn(total_timesteps=LEARNING_STARTS, log_interval=None)  # fills the buffer, no update yet
    model.train(gradient_steps=50, batch_size=model.batch_size)  # warm-up (and JAX compilation: the same shapes)
    done, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        model.train(gradient_steps=50, batch_size=model.batch_size)
        done += 50
    rate = done / (time.perf_counter() - t0)
    model.get_env().close()
    return rate


class _Timer(BaseCallback):
    """Time of the learn steps after learning_starts (the updates run from there on)."""

    def __init__(self) -> None:
        super().__init__()
        self.t_start: float | None = None
        self.steps_start = 0

    def _on_step(self) -> bool:
        if self.t_start is None and self.num_timesteps >= LEARNING_STARTS:
            self.t_start, self.steps_start = time.perf_counter(), self.num_timesteps
        return True


def learn_rate(variant: str, steps: int, seed: int) -> float:
    """Env steps/s of SB3's learn loop with the variant's updates."""
    return _learn_rate(_model(variant, seed), steps)


def _learn_rate(model: object, steps: int) -> float:
    timer = _Timer()
    model.learn(total_timesteps=LEARNING_STARTS + steps, callback=timer, log_interval=None)
    rate = (model.num_timesteps - timer.steps_start) / (time.perf_counter() - timer.t_start)
    model.get_env().close()
    return rate


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated names of VARIANTS")
    parser.add_argument("--learners", default=",".join(LEARNERS), help="comma-separated names of LEARNERS (the sbx "
                        "ones are skipped where sbx is not installed)")
    parser.add_argument("--env-copies", default="1,2", help="comma-separated numbers of env copies in subprocesses")
    parser.add_argument("--update-seconds", type=float, default=15.0, help="seconds of model.train per variant")
    parser.add_argument("--learn-steps", type=int, default=3000, help="learn steps per variant after the warm-up")
    parser.add_argument("--env-steps", type=int, default=5000, help="random-action env steps")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--seed", type=int, default=0, help="seed")
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    args = parser.parse_args(argv)
    names = [n for n in args.variants.split(",") if n]
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        parser.error(f"unknown variant(s) {unknown}; known: {sorted(VARIANTS)}")
    learners = [n for n in args.learners.split(",") if n]
    unknown = [n for n in learners if n not in LEARNERS]
    if unknown:
        parser.error(f"unknown learner(s) {unknown}; known: {list(LEARNERS)}")
    try:
        copies = [int(c) for c in args.env_copies.split(",") if c]
    except ValueError:
        parser.error(f"--env-copies takes comma-separated integers, got {args.env_copies!r}")
    if any(c < 1 for c in copies):
        parser.error(f"--env-copies must be >= 1, got {args.env_copies!r}")
    torch.set_num_threads(args.threads)
    if args.threads == 1:  # the SBX learners on one thread too (read when XLA's CPU backend starts, below)
        os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
    load = os.getloadavg()[0]
    env_sps = env_rate(args.env_steps, args.seed)
    print(f"load {load:.2f}; env (defend, ATACOM, random actions): {env_sps:.0f} steps/s")
    rows = []
    print(f"{'variant':24s} {'net':>10s} {'batch':>5s} {'ratio':>5s} {'envs':>4s} {'upd/s':>7s} {'learn st/s':>10s} "
          f"{'s/100k':>7s}")
    for name in names:
        net, batch, train_freq, gradient_steps, n_envs = VARIANTS[name]
        ratio = gradient_steps / (train_freq * n_envs)
        ups = update_rate(name, args.update_seconds, args.seed)
        sps = learn_rate(name, args.learn_steps, args.seed)
        row = {"variant": name, "net_arch": net, "batch_size": batch, "train_freq": train_freq,
               "gradient_steps": gradient_steps, "n_envs": n_envs, "update_ratio": ratio, "updates_per_s": ups,
               "learn_steps_per_s": sps, "s_per_100k": 1e5 / sps}
        rows.append(row)
        print(f"{name:24s} {str(net):>10s} {batch:5d} {ratio:5.2f} {n_envs:4d} {ups:7.1f} {sps:10.1f} "
              f"{1e5 / sps:7.0f}", flush=True)
    learner_rows = []
    if learners:
        print(f"\nlearners at {LEARNER_NET}, batch {LEARNER_BATCH}, one update every {LEARNER_TRAIN_FREQ} env steps")
        print(f"{'learner':12s} {'upd/s':>7s} {'learn st/s':>10s} {'s/100k':>7s}")
    for name in learners:
        if learner_class(name) is None:
            print(f"{name:12s} skipped: {LEARNERS[name][0]} is not installed (pip install -e '.[jax]')")
            learner_rows.append({"learner": name, "skipped": f"{LEARNERS[name][0]} not installed"})
            continue
        ups = _update_rate(_learner_model(name, args.seed), args.update_seconds)
        sps = _learn_rate(_learner_model(name, args.seed), args.learn_steps)
        learner_rows.append({"learner": name, "updates_per_s": ups, "learn_steps_per_s": sps, "s_per_100k": 1e5 / sps})
        print(f"{name:12s} {ups:7.1f} {sps:10.1f} {1e5 / sps:7.0f}", flush=True)
    copy_rows = []
    if copies:
        print(f"\nenv copies in subprocesses (random actions; 1 in this process: {env_sps:.0f} steps/s)")
    for n in copies:
        sps = subprocess_env_rate(n, args.env_steps, args.seed)
        copy_rows.append({"copies": n, "env_steps_per_s": sps})
        print(f"{n} copies: {sps:7.0f} env steps/s", flush=True)
    result = {"threads": args.threads, "load_before": load, "load_after": os.getloadavg()[0],
              "env_steps_per_s": env_sps, "variants": rows, "learners": learner_rows, "env_copies": copy_rows,
              "torch": torch.__version__, "numpy": np.__version__}
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
