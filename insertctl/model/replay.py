"""Prioritized Experience Replay (Schaul et al., proportional variant), as the compliant-hand
paper's TD3 uses it (Sec. IV-A, "RL policy").

A transition i is replayed with probability

    P(i) = p_i^alpha / sum_k p_k^alpha                           (PER eq. 1)

where p_i = |delta_i| + eps is its last TD error. The bias this brings is corrected by the
importance-sampling weights

    w_i = (N * P(i))^-beta / max_j w_j                           (PER, Sec. 3.4)

with beta annealed linearly from beta0 to 1 over the run. New transitions get the largest
priority seen so far, so each is replayed at least once.

`SumTree` holds p^alpha in the leaves of a complete binary tree whose inner nodes are the sums
of their children: the total is the root, an update rewrites one leaf and its log2(n)
ancestors, and drawing with probability proportional to priority is a descent from the root.
A second tree of minima gives max_j w_j (the smallest priority) in O(1).
"""

from __future__ import annotations

import numpy as np


class SumTree:
    """Sums (and minima) over `capacity` non-negative leaves, in flat arrays: node 1 is the
    root, node i has children 2i and 2i + 1, leaf j sits at node size + j."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError("capacity must be >= 1")
        self.capacity = capacity
        self.size = 1 << max(0, (capacity - 1).bit_length())
        self.sums = np.zeros(2 * self.size)
        self.mins = np.full(2 * self.size, np.inf)
        self.depth = self.size.bit_length() - 1

    @property
    def total(self) -> float:
        return float(self.sums[1])

    @property
    def min(self) -> float:
        return float(self.mins[1])

    def __getitem__(self, index):
        return self.sums[np.asarray(index) + self.size]

    def update(self, index, value) -> None:
        """Set leaves `index` (int or array) to `value`, then each ancestor level once:
        O(k log n) for k leaves, and every inner node recomputed from its children (no drift
        from adding differences)."""
        nodes = np.atleast_1d(np.asarray(index, dtype=np.int64)) + self.size
        values = np.broadcast_to(np.asarray(value, dtype=float), nodes.shape)
        if np.any(values < 0) or not np.all(np.isfinite(values)):
            raise ValueError("priorities must be finite and >= 0")
        self.sums[nodes] = values
        self.mins[nodes] = values
        for _ in range(self.depth):
            nodes = np.unique(nodes // 2)
            left, right = 2 * nodes, 2 * nodes + 1
            self.sums[nodes] = self.sums[left] + self.sums[right]
            self.mins[nodes] = np.minimum(self.mins[left], self.mins[right])

    def find(self, mass) -> np.ndarray:
        """For each prefix mass in [0, total), the leaf whose interval holds it: one descent
        per level for the whole batch."""
        mass = np.array(mass, dtype=float, ndmin=1)
        nodes = np.ones(mass.shape, dtype=np.int64)
        for _ in range(self.depth):
            left = 2 * nodes
            go_right = mass >= self.sums[left]
            mass = np.where(go_right, mass - self.sums[left], mass)
            nodes = np.where(go_right, left + 1, left)
        # rounding can step past the last non-empty leaf: fall back to the left neighbour
        leaves = np.minimum(nodes - self.size, self.capacity - 1)
        empty = self.sums[leaves + self.size] <= 0
        while np.any(empty):
            leaves = np.where(empty, leaves - 1, leaves)
            empty = self.sums[leaves + self.size] <= 0
        return leaves


class PrioritizedReplay:
    """A ring buffer of transitions with the sum-tree over their priorities.

    Fields are declared once (`shapes`: name -> shape of one item); `add` takes one item of
    each, `sample` returns a batch of each plus the indices and IS weights.
    """

    def __init__(
        self,
        capacity: int,
        shapes: dict[str, tuple[int, ...]],
        alpha: float = 0.6,
        beta0: float = 0.4,
        beta_steps: int = 10_000,
        eps: float = 1e-6,
    ) -> None:
        self.capacity, self.alpha, self.beta0 = capacity, alpha, beta0
        self.beta_steps, self.eps = max(1, beta_steps), eps
        self.tree = SumTree(capacity)
        self.data = {k: np.zeros((capacity, *s), dtype=np.float32) for k, s in shapes.items()}
        self.next = 0  # where the next transition goes
        self.count = 0  # transitions held
        self.max_priority = 1.0
        self.samples_drawn = 0  # sample() calls: beta's schedule

    def __len__(self) -> int:
        return self.count

    @property
    def beta(self) -> float:
        """beta0 → 1, linearly over beta_steps sample() calls, then 1."""
        frac = min(1.0, self.samples_drawn / self.beta_steps)
        return self.beta0 + (1.0 - self.beta0) * frac

    def add(self, **item) -> int:
        i = self.next
        for k, buf in self.data.items():
            buf[i] = item[k]
        self.tree.update(i, self.max_priority**self.alpha)
        self.next = (i + 1) % self.capacity
        self.count = min(self.count + 1, self.capacity)
        return i

    def sample(self, batch: int, rng: np.random.Generator):
        """Stratified proportional draw: the total split into `batch` equal segments and one
        uniform draw in each (PER, Appendix B.2.1). Returns (items, indices, weights)."""
        if self.count == 0:
            raise ValueError("the replay buffer is empty")
        total = self.tree.total
        edges = np.arange(batch) * (total / batch)
        mass = edges + rng.random(batch) * (total / batch)
        idx = self.tree.find(np.minimum(mass, np.nextafter(total, 0)))
        prob = self.tree[idx] / total
        beta = self.beta
        weights = (self.count * prob) ** -beta
        w_max = (self.count * self.tree.min / total) ** -beta  # the smallest priority's weight
        self.samples_drawn += 1
        items = {k: v[idx] for k, v in self.data.items()}
        return items, idx, (weights / w_max).astype(np.float32)

    def update_priorities(self, idx, td_errors) -> None:
        p = np.abs(np.asarray(td_errors, dtype=float)) + self.eps
        self.max_priority = max(self.max_priority, float(p.max()))
        self.tree.update(idx, p**self.alpha)

    # ---- checkpoints ---------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "data": {k: v[: self.count].copy() for k, v in self.data.items()},
            "priorities": self.tree[np.arange(self.count)].copy(),
            "next": self.next,
            "count": self.count,
            "max_priority": self.max_priority,
            "samples_drawn": self.samples_drawn,
        }

    def load_state_dict(self, state: dict) -> None:
        n = int(state["count"])
        for k, v in self.data.items():
            v[:] = 0
            if k in state["data"]:  # a field added since the state was saved stays 0
                v[:n] = state["data"][k]
        self.tree = SumTree(self.capacity)
        if n:
            self.tree.update(np.arange(n), state["priorities"])
        self.next, self.count = int(state["next"]), n
        self.max_priority = float(state["max_priority"])
        self.samples_drawn = int(state["samples_drawn"])
