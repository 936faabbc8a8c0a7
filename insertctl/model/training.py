"""What the torch models' training loops share."""

from __future__ import annotations

import math

from insertctl.model.params import TRAIN_THREADS


class EarlyStopping:
    """Keep the weights of the best validation score; stop after `patience` epochs without a
    better one (by more than `tol`)."""

    def __init__(self, patience: int, tol: float) -> None:
        self.patience, self.tol = patience, tol
        self.best, self.state, self.stale = math.inf, None, 0

    def update(self, score: float, net) -> bool:
        """Record an epoch's validation score; True when training should stop."""
        if score < self.best - self.tol:
            self.best, self.stale = score, 0
            self.state = {k: v.detach().clone() for k, v in net.state_dict().items()}
            return False
        self.stale += 1
        return self.stale >= self.patience

    def restore(self, net) -> None:
        net.load_state_dict(self.state)


def set_threads(torch, threads: int) -> None:
    """torch's threads for a fit: its params' `threads`, 0 meaning TRAIN_THREADS. Set only
    where they differ: setting them where they already were gave the same weights, but the
    ViT's fits took 8-25 % longer (2 cores)."""

    n = threads or TRAIN_THREADS
    if torch.get_num_threads() != n:
        torch.set_num_threads(n)
