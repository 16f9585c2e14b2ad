"""Run one challenge-style agent in its own process, so that whatever it does it cannot take the tournament down.

The child (multiprocessing 'spawn', one pipe) imports the agent factory ``"module:function"``, builds its own
``env_info`` (MuJoCo objects do not pickle) and answers ``reset`` and ``draw_action`` requests, timing each
``draw_action`` itself so the parent's pipe overhead is not charged to the agent. The per-step ``draw_action`` round
trip skips pickle: the observation goes as its raw float64 bytes and the answer as a small header (compute seconds,
shape) and the action's raw float64 bytes; every other message (build, reset, close, faults) is pickled. Every
failure reaches the parent as an :class:`AgentFault` whose ``kind`` is one of :data:`FAULT_KINDS`:

- ``build``: the factory could not be imported or raised, or the build exceeded ``build_timeout_s``;
- ``exception``: ``reset``/``draw_action`` raised (the child's traceback is in the message);
- ``timeout``: no answer within ``timeout_s`` (a hard limit, e.g. 2 s; the 20 ms soft rule is the match's); the
  child is killed;
- ``died``: the child process exited;
- ``invalid_action``: the action is not a finite float array of ``expected_shape``.

After any fault the child is gone (killed if needed), and :meth:`AgentProcess.close` always reaps it.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing as mp
import os
import pickle
import select
import signal
import struct
import threading
import time
import traceback
from multiprocessing.connection import Connection
from typing import Any, NoReturn

import numpy as np

from arena.agents import load_factory

FAULT_KINDS = ("build", "exception", "timeout", "died", "invalid_action")

#: first byte of the raw messages of the draw_action round trip (a pickled message starts with b"\x80")
_ACT = b"A"
_ACTION = b"O"
#: raw answer header: compute seconds and the action's number of dimensions, then one int64 per dimension
_ANSWER_HEAD = struct.Struct("<dq")
_DIMS = [struct.Struct(f"<{k}q") for k in range(8)]


class AgentFault(RuntimeError):  # noqa: N818 - the name the tournament spec uses
    """An agent failed in a way that forfeits its game; ``kind`` is one of :data:`FAULT_KINDS`."""

    def __init__(self, kind: str, message: str) -> None:
        if kind not in FAULT_KINDS:
            raise ValueError(f"unknown fault kind {kind!r}")
        super().__init__(f"{kind}: {message}")
        self.kind = kind
        self.message = message


_HEADER = struct.Struct("!i")


class _Reader:
    """Messages in ``multiprocessing.Connection``'s framing (4-byte big-endian length, then the bytes) read from the
    connection's file descriptor: one read per message when it arrives whole, where ``Connection.recv_bytes`` reads
    the length and the bytes separately. Bytes beyond the message are kept for the next one."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.buffer = b""

    def read(self) -> bytes:
        buf = self.buffer
        while True:
            if len(buf) >= _HEADER.size:
                end = _HEADER.size + _HEADER.unpack_from(buf)[0]
                if len(buf) >= end:
                    self.buffer = buf[end:]
                    return buf[_HEADER.size:end]
                chunk = os.read(self.fd, max(65536, end - len(buf)))
            else:
                chunk = os.read(self.fd, 65536)
            if not chunk:
                raise EOFError("connection closed")
            buf += chunk


def _write_message(fd: int, payload: bytes) -> None:
    """``Connection.send_bytes`` in one write (the same framing, without its checks and copies)."""
    data = memoryview(_HEADER.pack(len(payload)) + payload)
    while data:
        data = data[os.write(fd, data):]


def _watch_parent(parent_pid: int) -> None:
    # If the parent is SIGKILLed nobody will close our pipe while the agent is busy: exit on our own.
    while True:
        time.sleep(0.5)
        if os.getppid() != parent_pid:
            os._exit(3)


def _child_main(conn: Connection, factory: str, request: dict[str, Any], parent_pid: int) -> None:
    """The agent process: build the agent, then serve requests until 'close' or the pipe closes."""
    # Ctrl-C goes to the whole process group; the parent decides when we stop, not the terminal.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # An agent is batch work: its wake-up (the parent's request) does not preempt the parent, which sends both
    # requests before it waits (one context switch less per step when everything shares one core).
    with contextlib.suppress(AttributeError, OSError):
        os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    try:
        env_info = None
        info: dict[str, Any] = {}
        if request.get("robot") is not None:
            from arena.world import AirHockeyWorld

            world = AirHockeyWorld(request["robot"], n_robots=2)
            env_info = world.env_info(int(request.get("robot_id", 1)))
            info["n_joints"] = int(env_info["robot"]["n_joints"])
        agent = load_factory(factory)(env_info, **dict(request.get("kwargs") or {}))
    except BaseException:  # anything the agent's code raises is its build failure
        conn.send(("build", traceback.format_exc()))
        return
    conn.send(("ok", info))
    reader = _Reader(conn.fileno())
    fd = conn.fileno()
    while True:
        try:
            message = reader.read()
        except (EOFError, OSError):
            return
        fast = message[:1] == _ACT
        try:
            if fast:
                op, payload = "act", np.frombuffer(message, dtype=float, offset=1).copy()
            else:
                op, payload = pickle.loads(message)
        except BaseException:
            conn.send(("exception", traceback.format_exc()))
            continue
        if op == "close":
            return
        try:
            if op == "reset":
                agent.reset()
                conn.send(("ok", None))
            elif op == "act":
                t0 = time.perf_counter()
                action = agent.draw_action(payload)
                dt = time.perf_counter() - t0
                try:
                    arr = np.array(action, dtype=float)
                except (TypeError, ValueError) as exc:
                    conn.send(("invalid", f"action is not a float array: {exc}"))
                    continue
                if fast and arr.ndim < len(_DIMS):
                    head = _ANSWER_HEAD.pack(dt, arr.ndim) + _DIMS[arr.ndim].pack(*arr.shape)
                    _write_message(fd, b"".join((_ACTION, head, arr.tobytes())))
                else:
                    conn.send(("ok", (arr, dt)))
            else:
                conn.send(("exception", f"unknown request {op!r}"))
        except BaseException:
            conn.send(("exception", traceback.format_exc()))


def _decode_answer(message: bytes) -> tuple[str, Any]:
    """A child's answer: the raw draw_action answer as ("ok", (action, seconds)), anything else unpickled."""
    if message[:1] != _ACTION:
        return pickle.loads(message)
    seconds, ndim = _ANSWER_HEAD.unpack_from(message, 1)
    offset = 1 + _ANSWER_HEAD.size
    shape = _DIMS[ndim].unpack_from(message, offset)
    offset += _DIMS[ndim].size
    action = np.frombuffer(message, dtype=float, offset=offset).reshape(shape).copy()
    return "ok", (action, seconds)


class AgentProcess:
    """A challenge agent (``reset()``, ``draw_action(obs)``) living in a child process.

    ``env_info_request``: ``{"robot": "iiwa14" | "planar3" | None, "robot_id": 1 | 2, "kwargs": {...},
    "expected_shape": (2, n)}``; with ``robot`` None the factory gets ``env_info=None`` (for tests and agents that
    need none). ``expected_shape`` defaults to (2, n_joints) of the robot, or to no check without a robot.
    """

    def __init__(self, factory: str, env_info_request: dict[str, Any], timeout_s: float = 2.0,
                 build_timeout_s: float = 120.0) -> None:
        self.factory = factory
        self.request = dict(env_info_request)
        self.timeout_s = float(timeout_s)
        self.build_timeout_s = float(build_timeout_s)
        shape = self.request.pop("expected_shape", None)
        self.expected_shape: tuple[int, ...] | None = None if shape is None else tuple(int(s) for s in shape)
        self._proc: Any = None
        self._conn: Connection | None = None
        self._poller: Any = None
        self._reader: _Reader | None = None
        self.info: dict[str, Any] = {}

    # ------------------------------------------------------------------------------------------ lifecycle
    def start(self, wait: bool = True) -> AgentProcess:
        """Spawn the child and, with ``wait``, wait until the agent is built (else ``AgentFault('build')``).

        ``start(wait=False)`` then :meth:`wait_ready` lets two agents build at the same time.
        """
        ctx = mp.get_context("spawn")
        parent_conn, child_conn = ctx.Pipe(duplex=True)
        self._proc = ctx.Process(target=_child_main, args=(child_conn, self.factory, self.request, os.getpid()),
                                 daemon=True, name=f"agent:{self.factory}")
        try:
            self._proc.start()
        finally:
            child_conn.close()
        self._conn = parent_conn
        self._poller = select.poll()
        self._poller.register(parent_conn.fileno(), select.POLLIN)
        self._reader = _Reader(parent_conn.fileno())
        return self.wait_ready() if wait else self

    def wait_ready(self) -> AgentProcess:
        """Wait for the build started by ``start(wait=False)``; raises ``AgentFault('build')`` if it fails."""
        if self._conn is None:
            raise AgentFault("build", f"agent {self.factory} was not started")
        status, payload = self._receive(self.build_timeout_s, during="build", fault_kind="build")
        if status != "ok":
            self._fail("build", str(payload))
        self.info = payload
        if self.expected_shape is None and "n_joints" in payload:
            self.expected_shape = (2, payload["n_joints"])
        return self

    def close(self) -> None:
        """Stop the child (politely, then by force) and reap it; safe to call more than once."""
        proc, conn = self._proc, self._conn
        self._proc = self._conn = self._poller = self._reader = None
        if conn is not None:
            with contextlib.suppress(OSError, ValueError):
                if proc is not None and proc.is_alive():
                    conn.send(("close", None))
            conn.close()
        if proc is not None:
            proc.join(0.5)
            if proc.is_alive():
                proc.kill()
                proc.join(5.0)
            proc.close()

    def __enter__(self) -> AgentProcess:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    # ------------------------------------------------------------------------------------------ requests
    def reset(self) -> None:
        """Call the agent's ``reset()`` (an episode or a serve starts)."""
        self._call("reset", None)

    def draw_action(self, obs: np.ndarray) -> tuple[np.ndarray, float]:
        """The agent's action for ``obs`` and its compute time in seconds, measured in the child."""
        self.request_action(obs)
        return self.collect_action()

    def request_action(self, obs: np.ndarray) -> None:
        """Send ``obs`` without waiting, so that two agents can think at the same time (see collect_action)."""
        obs = np.asarray(obs, dtype=float)
        if obs.ndim != 1:
            self._send("act", obs)
            return
        if self._conn is None:
            raise AgentFault("died", f"agent {self.factory} is not running")
        try:
            _write_message(self._conn.fileno(), _ACT + obs.tobytes())
        except (OSError, ValueError):
            self._fail("died", self._death_note())

    def collect_action(self) -> tuple[np.ndarray, float]:
        """The answer to the last :meth:`request_action`: (action, compute seconds), validated."""
        action, seconds = self._answer("act")
        if self.expected_shape is not None and action.shape != self.expected_shape:
            self._fail("invalid_action", f"action shape {action.shape}, expected {self.expected_shape}")
        if not np.all(np.isfinite(action)):
            self._fail("invalid_action", "action contains NaN or inf")
        return action, float(seconds)

    def act(self, obs: np.ndarray) -> tuple[np.ndarray, float]:
        """:meth:`draw_action` under the name ``arena.match``'s ``Player`` protocol uses."""
        return self.draw_action(obs)

    def _call(self, op: str, payload: Any) -> Any:
        self._send(op, payload)
        return self._answer(op)

    def _send(self, op: str, payload: Any) -> None:
        if self._conn is None:
            raise AgentFault("died", f"agent {self.factory} is not running")
        try:
            self._conn.send((op, payload))
        except (OSError, ValueError):
            self._fail("died", self._death_note())

    def _answer(self, op: str) -> Any:
        status, result = self._receive(self.timeout_s, during=op, fault_kind="timeout")
        if status == "ok":
            return result
        self._fail("invalid_action" if status == "invalid" else "exception", str(result))

    def _receive(self, timeout_s: float, during: str, fault_kind: str) -> tuple[str, Any]:
        assert self._conn is not None
        try:
            if not self._wait_readable(timeout_s):
                if self._proc is not None and not self._proc.is_alive():
                    self._fail("died", self._death_note())
                self._fail(fault_kind, f"no answer to {during} within {timeout_s:g} s (killed)")
            return _decode_answer(self._reader.read())
        except (EOFError, OSError):
            self._fail("died", self._death_note())
        except BaseException:
            # KeyboardInterrupt and friends: do not leave the child behind.
            self.close()
            raise

    def _wait_readable(self, timeout_s: float) -> bool:
        """True once the child's answer (or its end: the pipe closes) can be read, False after ``timeout_s``."""
        # one persistent poll object: Connection.poll builds a selector per call, which costs more than the pipe
        return bool(self._poller.poll(max(0, math.ceil(timeout_s * 1e3))))

    def _death_note(self) -> str:
        proc = self._proc
        if proc is None:
            return "agent process is gone"
        proc.join(1.0)
        code = proc.exitcode
        return f"agent process exited (exit code {code})" if code is not None else "agent process stopped answering"

    def _fail(self, kind: str, message: str) -> NoReturn:
        """Kill and reap the child, then raise the fault."""
        self.close()
        raise AgentFault(kind, message)
