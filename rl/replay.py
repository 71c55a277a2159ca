"""FIFO experience replay with uniformly random mini-batches (the paper's replay memory)."""

from __future__ import annotations

import numpy as np
import torch


class ReplayBuffer:
    """A ring of transitions stored as NumPy arrays, one per named field.

    Args:
        capacity: transitions kept; the oldest is overwritten first (FIFO).
        fields: ``{name: (shape, dtype)}`` of one transition's fields.
    """

    def __init__(self, capacity: int, fields: dict[str, tuple[tuple[int, ...], type]]):
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self.data = {name: np.zeros((capacity,) + tuple(shape), dtype)
                     for name, (shape, dtype) in fields.items()}
        self.size = 0
        self.cursor = 0

    def __len__(self) -> int:
        return self.size

    def add(self, **batch: np.ndarray) -> None:
        """Append a batch of transitions (every field with the same leading length)."""
        if set(batch) != set(self.data):
            raise ValueError(f"transition fields {sorted(batch)} != {sorted(self.data)}")
        n = len(next(iter(batch.values())))
        index = (self.cursor + np.arange(n)) % self.capacity
        for name, value in batch.items():
            self.data[name][index] = value
        self.cursor = int((self.cursor + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch_size: int, random: np.random.Generator) -> dict[str, torch.Tensor]:
        """A uniformly random mini-batch (with replacement) as torch tensors."""
        if self.size == 0:
            raise ValueError("cannot sample an empty replay buffer")
        index = random.integers(0, self.size, batch_size)
        return {name: torch.from_numpy(array[index]) for name, array in self.data.items()}
