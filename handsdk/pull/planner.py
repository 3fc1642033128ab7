"""The motion planner seed 004 left as future work (Sec. VI-B): a search through the forward model.

"Each node has 3^7 possible followers: increasing, keeping or decreasing joint angle for 7
joints. Therefore, heuristics like greedy search have to be employed." From a state (theta, h),
all 2187 successors theta + step * {-1, 0, +1}^7 (inside the joint limits) go through the forward
model in one batch; the evaluator drops those it calls unstable; the ``beam`` best of the rest are
kept, and the search repeats from them until a state is within ``step`` of the target on every
joint. ``beam=1`` is greedy search. Best: nearest (joints scaled to [-1, 1]) a point that runs
ahead on the straight line start -> target, the path interpolation control follows (seed 004
Sec. I-B: interpolation works because of stable zones around it): ``lead`` steps ahead of where
the state projects on the line, so the search keeps to the line where it is stable, leaves it
where it is not, and always progresses.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.pull.forward_model import ForwardModel, motor_range

Array = npt.NDArray[np.float64]
Evaluator = Callable[[Array, Array], npt.NDArray[np.bool_]]  # (N, 7), (N, 14) -> stable (N,)
MOVES = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=7)))  # (2187, 7)
STEP = 0.005  # rad per joint per 10 ms step: 0.5 rad/s, about the pace of the operators' 3 s motions
LEAD = 2.0  # steps ahead on the line


@dataclass(frozen=True)
class Plan:
    """``motors`` (T, 7) rad from the start to the target, ``touch`` (T, 14) predicted;
    ``reached``: the last state is within one step of the target; ``blocked``: steps where no
    successor was called stable (the search then took the best of all successors)."""

    motors: Array
    touch: Array
    reached: bool
    blocked: int


class Planner:
    """Greedy (``beam=1``) or beam search over the 3^7 successors of each state."""

    def __init__(self, model: ForwardModel, evaluator: Evaluator, step: float = STEP, beam: int = 1,
                 max_steps: int = 600, lead: float = LEAD) -> None:
        if step <= 0 or beam < 1 or max_steps < 1:
            raise ConfigurationError(f"planner needs step > 0, beam >= 1, max_steps >= 1; got {step}, {beam}, {max_steps}")
        self.model, self.evaluator = model, evaluator
        self.step, self.beam, self.max_steps, self.lead = step, beam, max_steps, lead
        self.lower, self.upper = motor_range()

    def _scaled(self, q: Array) -> Array:
        return np.asarray(2 * (q - self.lower) / (self.upper - self.lower) - 1)

    def _cost(self, parents: Array, q: Array, start: Array, goal: Array) -> Array:
        """Distance of successors ``q`` (B, 2187, 7) from the point ``lead`` steps ahead of where
        each parent (B, 7) projects on the line start -> goal."""
        a, b = self._scaled(start), self._scaled(goal)
        d = b - a
        length = max(float(np.linalg.norm(d)), 1e-12)
        ahead = self.lead * float(np.linalg.norm(self._scaled(goal) - self._scaled(goal - self.step))) / length
        t = np.clip((self._scaled(parents) - a) @ d / length**2 + ahead, 0.0, 1.0)
        aim = a + t[:, None] * d  # (B, 7)
        return np.asarray(np.linalg.norm(self._scaled(q) - aim[:, None, :], axis=2).reshape(-1))

    def expand(self, motors: Array, touch: Array, goal: Array, start: Array | None = None
               ) -> tuple[Array, Array, Array, npt.NDArray[np.bool_]]:
        """All successors of the states (B, 7), (B, 14): their motors (B*2187, 7), predicted touch,
        cost (to ``goal``, off the line from ``start``; default the first state) and stability,
        in one forward pass."""
        b = len(motors)
        nxt = np.clip(motors[:, None, :] + self.step * MOVES[None], self.lower, self.upper).reshape(-1, 7)
        cur = np.repeat(motors, len(MOVES), axis=0)
        h = self.model.predict(cur, nxt, np.repeat(touch, len(MOVES), axis=0))
        cost = self._cost(motors, nxt.reshape(b, len(MOVES), 7), motors[0] if start is None else start, goal)
        stable = self.evaluator(nxt, h)
        return nxt, h, cost, stable.reshape(b * len(MOVES))

    def next_state(self, motors: npt.ArrayLike, touch: npt.ArrayLike, goal: npt.ArrayLike,
                   start: npt.ArrayLike | None = None) -> tuple[Array, Array, bool]:
        """One greedy planning step from a measured state (the line from ``start``, default this
        state): the next motors (7,), their predicted touch (14,), and whether a stable successor
        existed."""
        nxt, h, cost, stable = self.expand(np.atleast_2d(motors).astype(float), np.atleast_2d(touch).astype(float),
                                           np.asarray(goal, dtype=float),
                                           None if start is None else np.asarray(start, dtype=float))
        pick = int(np.argmin(np.where(stable, cost, np.inf))) if stable.any() else int(np.argmin(cost))
        return nxt[pick], h[pick], bool(stable.any())

    def plan(self, motors: npt.ArrayLike, touch: npt.ArrayLike, goal: npt.ArrayLike) -> Plan:
        """A motion from (``motors``, ``touch``) to the target ``goal`` (7,) rad."""
        g = np.asarray(goal, dtype=float)
        q, h = np.atleast_2d(motors).astype(float), np.atleast_2d(touch).astype(float)
        line_start = q[0].copy()
        history: list[tuple[Array, Array, Array]] = []  # per depth: motors, touch, parent index
        blocked = 0
        for _ in range(self.max_steps):
            if np.any(np.all(np.abs(q - g) <= self.step + 1e-9, axis=1)):
                break
            nxt, hn, cost, stable = self.expand(q, h, g, line_start)
            if not stable.any():
                blocked += 1
            score = np.where(stable, cost, np.inf) if stable.any() else cost
            order = np.argsort(score)
            picks: list[int] = []
            seen: set[bytes] = set()
            for i in order:  # distinct successors only (beams meet)
                key = np.round(nxt[i] / self.step).astype(np.int64).tobytes()
                if key not in seen:
                    seen.add(key)
                    picks.append(int(i))
                if len(picks) == self.beam:
                    break
            idx = np.array(picks)
            history.append((nxt[idx], hn[idx], idx // len(MOVES)))
            q, h = nxt[idx], hn[idx]
        best = int(np.argmin(np.max(np.abs(q - g), axis=1)))
        reached = bool(np.max(np.abs(q[best] - g)) <= self.step + 1e-9)
        path_q, path_h = [], []
        for mq, mh, parent in reversed(history):
            path_q.append(mq[best])
            path_h.append(mh[best])
            best = int(parent[best])
        start_q, start_h = np.asarray(motors, dtype=float).reshape(7), np.asarray(touch, dtype=float).reshape(14)
        return Plan(np.vstack([start_q, *reversed(path_q)]), np.vstack([start_h, *reversed(path_h)]), reached, blocked)
