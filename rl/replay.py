"""Experience replay: the FIFO memory with uniformly random mini-batches (the paper's replay
memory, CACER and DDPG), and the prioritised memory of CACER-DPER (``SumTree``,
``PrioritizedReplayBuffer``: proportional prioritisation, Schaul et al. 2016)."""

from __future__ import annotations

import numpy as np
import torch


def _storage(capacity: int, fields: dict[str, tuple[tuple[int, ...], type]]):
    """(capacity, {name: zeros of (capacity, *shape)}) for a memory's fields."""
    if capacity < 1:
        raise ValueError(f"replay capacity must be >= 1, got {capacity}")
    return capacity, {name: np.zeros((capacity,) + tuple(shape), dtype)
                      for name, (shape, dtype) in fields.items()}


class ReplayBuffer:
    """A ring of transitions stored as NumPy arrays, one per named field.

    Args:
        capacity: transitions kept; the oldest is overwritten first (FIFO).
        fields: ``{name: (shape, dtype)}`` of one transition's fields.
    """

    def __init__(self, capacity: int, fields: dict[str, tuple[tuple[int, ...], type]]):
        self.capacity, self.data = _storage(capacity, fields)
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


def annealed_beta(beta0: float, progress: float) -> float:
    """The importance-sampling exponent beta: ``beta0`` at the start of training
    (``progress`` 0), rising linearly to 1 at its end (``progress`` 1, and beyond)."""
    return beta0 + (1.0 - beta0) * min(max(progress, 0.0), 1.0)


class SumTree:
    """Priorities of ``capacity`` slots in a complete binary tree whose every node holds the
    sum of its two children: the root holds the total, and a cumulative value finds its slot
    in log2(capacity) steps (Schaul et al. 2016, appendix B.2.1). The leaves are a power of
    two (the ones past ``capacity`` hold 0), so every slot is at the same depth and a batch of
    slots moves up or down the tree together, one NumPy operation per level.

    Node ``i`` has children ``2i + 1`` and ``2i + 2``; slot ``j`` is node ``leaves - 1 + j``.
    """

    def __init__(self, capacity: int):
        if capacity < 1:
            raise ValueError(f"sum tree capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self.leaves = 1 << (capacity - 1).bit_length()
        self.nodes = np.zeros(2 * self.leaves - 1)

    @property
    def total(self) -> float:
        return float(self.nodes[0])

    def get(self, index) -> np.ndarray:
        """The priorities of slots ``index``."""
        return self.nodes[self.leaves - 1 + np.atleast_1d(index)]

    def set(self, index, priority) -> None:
        """Give slots ``index`` their ``priority`` (a slot named twice takes its last)."""
        index = np.atleast_1d(np.asarray(index, np.int64))
        priority = np.broadcast_to(np.asarray(priority, float), index.shape)
        if len(index) == 0:
            return
        if np.any(priority < 0) or not np.all(np.isfinite(priority)):
            raise ValueError("priorities must be finite and >= 0")
        if index.min() < 0 or index.max() >= self.capacity:
            raise IndexError(f"slots must lie in [0, {self.capacity})")
        index, last = np.unique(index[::-1], return_index=True)
        node = self.leaves - 1 + index
        self.nodes[node] = priority[::-1][last]
        while node[0] > 0:  # every slot is at the same depth: all parents are one level up
            node = np.unique((node - 1) // 2)
            self.nodes[node] = self.nodes[2 * node + 1] + self.nodes[2 * node + 2]

    def find(self, values) -> np.ndarray:
        """The slots of cumulative priorities ``values`` in [0, total): slot ``j`` covers
        [sum of the priorities before ``j``, that sum + priority ``j``)."""
        values = np.minimum(np.asarray(values, float), np.nextafter(self.total, 0.0))
        node = np.zeros(values.shape, np.int64)
        for _ in range(self.leaves.bit_length() - 1):  # one level down per pass
            left = 2 * node + 1
            left_sum = self.nodes[left]
            right = values >= left_sum
            # kept below the right child's sum, so rounding never walks into an empty slot
            values = np.where(right, np.minimum(values - left_sum,
                                                np.nextafter(self.nodes[left + 1], 0.0)), values)
            node = np.where(right, left + 1, left)
        return node - (self.leaves - 1)

    def sample(self, count: int, random: np.random.Generator) -> np.ndarray:
        """``count`` slots drawn in proportion to priority, stratified: the total is cut into
        ``count`` equal segments and one value is drawn uniformly in each."""
        if self.total <= 0:
            raise ValueError("cannot sample a sum tree whose priorities are all 0")
        return self.find(self.total * (np.arange(count) + random.random(count)) / count)


class PrioritizedReplayBuffer:
    """Transitions sampled in proportion to a priority each (prioritised experience replay,
    proportional variant: P(i) = p_i / sum_j p_j), NumPy arrays per field as ``ReplayBuffer``
    with a ``SumTree`` over the priorities.

    Every transition has an integer key: by default the memory numbers them as they arrive;
    a copy of a transition from another memory may keep that memory's key, and adding a key
    the memory holds already updates that transition (its priority, its fields, its age)
    instead of storing it twice. ``remove`` empties slots; a new transition takes an empty slot
    first (lowest first), else the oldest transition's, so a memory that is never ``remove``d
    from is a FIFO ring.

    Args:
        capacity: transitions kept.
        fields: ``{name: (shape, dtype)}`` of one transition's fields.
    """

    def __init__(self, capacity: int, fields: dict[str, tuple[tuple[int, ...], type]]):
        self.capacity, self.data = _storage(capacity, fields)
        self.tree = SumTree(capacity)
        self.keys = np.full(capacity, -1, np.int64)  # -1: an empty slot
        self.ages = np.zeros(capacity, np.int64)  # arrival number of each slot's transition
        self.slot_of: dict[int, int] = {}  # key -> slot of the transitions held
        self.arrivals = 0
        self.max_priority = 1.0  # the largest priority given so far: new transitions' default

    def __len__(self) -> int:
        return len(self.slot_of)

    def add(self, priority=None, key=None, **batch: np.ndarray) -> np.ndarray:
        """Store a batch of transitions (every field with the same leading length); returns
        their slots.

        Args:
            priority: each one's priority, or one for all (None: ``max_priority``, so a new
                transition is sampled soon at least once, Schaul et al. 2016).
            key: their keys (None: new keys, numbered by arrival). Of a key given twice the
                last one is kept; beyond ``capacity`` only the last ``capacity`` are.
        """
        if set(batch) != set(self.data):
            raise ValueError(f"transition fields {sorted(batch)} != {sorted(self.data)}")
        n = len(next(iter(batch.values())))
        key = (self.arrivals + np.arange(n) if key is None
               else np.atleast_1d(np.asarray(key, np.int64)))
        priority = np.broadcast_to(np.asarray(self.max_priority if priority is None else priority,
                                              float), (n,))
        _, last = np.unique(key[::-1], return_index=True)
        keep = np.sort(n - 1 - last)[-self.capacity:]
        key, priority = key[keep], priority[keep]
        batch = {name: np.asarray(value)[keep] for name, value in batch.items()}
        ages = self.arrivals + np.arange(len(key))
        self.arrivals += len(key)

        slots = np.array([self.slot_of.get(int(k), -1) for k in key], np.int64)
        held = slots >= 0
        self.ages[slots[held]] = ages[held]  # the newest now, so never evicted below
        slots[~held] = self._free(int((~held).sum()))
        for old in self.keys[slots[~held]]:
            if old >= 0:
                del self.slot_of[int(old)]
        for name, value in batch.items():
            self.data[name][slots] = value
        self.keys[slots] = key
        self.ages[slots] = ages
        self.slot_of.update(zip(key.tolist(), slots.tolist()))
        self.update(slots, priority)
        return slots

    def _free(self, count: int) -> np.ndarray:
        """``count`` slots for new transitions: the empty ones first, then the oldest's."""
        empty = np.flatnonzero(self.keys < 0)[:count]
        missing = count - len(empty)
        if missing == 0:
            return empty
        held = np.flatnonzero(self.keys >= 0)
        oldest = held[np.argpartition(self.ages[held], missing - 1)[:missing]]
        return np.concatenate([empty, oldest])

    def sample(self, batch_size: int, random: np.random.Generator
               ) -> tuple[np.ndarray, dict[str, torch.Tensor]]:
        """A mini-batch drawn in proportion to priority (stratified, with replacement): its
        slots (for ``update``, ``remove``, ``weights``) and its fields as torch tensors."""
        if len(self) == 0:
            raise ValueError("cannot sample an empty replay buffer")
        index = self.tree.sample(batch_size, random)
        return index, {name: torch.from_numpy(array[index]) for name, array in self.data.items()}

    def probabilities(self, index) -> np.ndarray:
        """P(i) = p_i / sum_j p_j of slots ``index``."""
        return self.tree.get(index) / self.tree.total

    def weights(self, index, beta: float) -> np.ndarray:
        """Importance-sampling weights of slots ``index``: w_i = (N P(i))^-beta / max_j w_j,
        N the transitions held and the max over all of them (the least likely one's weight),
        so the weights are at most 1 and only scale updates down (Schaul et al. 2016)."""
        held = np.flatnonzero(self.keys >= 0)
        n = len(held)
        smallest = self.tree.get(held).min() / self.tree.total
        return ((n * self.probabilities(index)) ** -beta
                / (n * smallest) ** -beta).astype(np.float32)

    def update(self, index, priority) -> None:
        """Give the transitions in slots ``index`` new priorities."""
        priority = np.broadcast_to(np.asarray(priority, float), np.shape(np.atleast_1d(index)))
        self.tree.set(index, priority)
        if priority.size:
            self.max_priority = max(self.max_priority, float(priority.max()))

    def remove(self, index) -> None:
        """Drop the transitions in slots ``index`` (empty slots are left as they are)."""
        index = np.unique(np.atleast_1d(np.asarray(index, np.int64)))
        index = index[self.keys[index] >= 0]
        for key in self.keys[index]:
            del self.slot_of[int(key)]
        self.keys[index] = -1
        self.tree.set(index, 0.0)
