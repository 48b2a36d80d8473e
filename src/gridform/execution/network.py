"""A seeded, in-process message network with faults: delay, reordering, loss, duplication.

Design. The decentralized executor (:mod:`.decentralized`) lets robots talk only
through a :class:`Network`. Every transmission is one draw from one
:class:`numpy.random.Generator`, in the order the (deterministic) event loop
transmits, so a seed fixes every fault:

* **loss** — a transmission is lost with probability ``loss``;
* **delay and reordering** — a delivered copy arrives ``delay + U[0, jitter]``
  time units after it was sent; with ``jitter > 0`` two messages on one link can
  overtake each other;
* **duplication** — a delivered transmission is delivered a second time, with its
  own latency, with probability ``dup``.

The network does not know what the messages mean; it counts them by kind
(:class:`NetworkStats`). The protocol on top must tolerate every fault: safety
may never depend on a message arriving, only liveness may (with ``loss < 1``
every retransmission has a chance).

Examples
--------
>>> net = Network(NetworkModel(loss=0.5, jitter=0.2), rng=3)
>>> [len(net.transmit(0.0, "ping")) for _ in range(6)]
[0, 0, 1, 0, 0, 0]
>>> net.stats.sent, net.stats.lost, net.stats.by_kind
(6, 5, {'ping': 6})
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .._checks import as_real
from .._typing import RngLike
from ..exceptions import InvalidInputError

__all__ = ["PERFECT_NETWORK", "Network", "NetworkModel", "NetworkStats"]


@dataclass(frozen=True)
class NetworkModel:
    """The faults of a simulated network (times in move times).

    Attributes
    ----------
    loss : float
        Probability in ``[0, 1)`` that a transmission is lost.
    delay : float
        Least latency of a delivered copy (>= 0).
    jitter : float
        Extra latency, uniform on ``[0, jitter]`` (>= 0); > 0 reorders messages.
    dup : float
        Probability in ``[0, 1]`` that a delivered transmission arrives twice.

    Examples
    --------
    >>> NetworkModel(loss=1.0)
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: loss must be in [0, 1), got 1.0
    """

    loss: float = 0.0
    delay: float = 0.0
    jitter: float = 0.0
    dup: float = 0.0

    def __post_init__(self) -> None:
        loss = as_real(self.loss, "loss", low=0, high=1)
        if loss >= 1:
            raise InvalidInputError(f"loss must be in [0, 1), got {loss}")
        checked = {
            "loss": loss,
            "delay": as_real(self.delay, "delay", low=0),
            "jitter": as_real(self.jitter, "jitter", low=0),
            "dup": as_real(self.dup, "dup", low=0, high=1),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def perfect(self) -> bool:
        """No loss, no latency, no duplication."""
        return self.loss == 0 and self.delay == 0 and self.jitter == 0 and self.dup == 0

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a JSON-ready dict."""
        return asdict(self)


PERFECT_NETWORK = NetworkModel()


@dataclass
class NetworkStats:
    """What a network carried.

    Attributes
    ----------
    sent : int
        Transmissions.
    lost : int
        Transmissions lost.
    duplicated : int
        Transmissions delivered twice.
    by_kind : dict of str to int
        Transmissions per message kind.
    """

    sent: int = 0
    lost: int = 0
    duplicated: int = 0
    by_kind: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (kinds sorted)."""
        return {
            "sent": self.sent,
            "lost": self.lost,
            "duplicated": self.duplicated,
            "by_kind": dict(sorted(self.by_kind.items())),
        }


class Network:
    """Draws the fate of every transmission of a :class:`NetworkModel`.

    Parameters
    ----------
    model : NetworkModel
        The faults.
    rng : int, Generator or None
        Seed of the faults.
    """

    def __init__(self, model: NetworkModel = PERFECT_NETWORK, rng: RngLike = None) -> None:
        if not isinstance(model, NetworkModel):
            raise InvalidInputError(f"network must be a NetworkModel, got {type(model).__name__}")
        self.model = model
        self.stats = NetworkStats()
        self._gen = np.random.default_rng(rng)

    def transmit(self, now: float, kind: str) -> list[float]:
        """Send one message of ``kind`` at ``now``: the times its copies arrive (0, 1 or 2).

        Parameters
        ----------
        now : float
            The time it is sent.
        kind : str
            The message kind (for the statistics).
        """
        m, s = self.model, self.stats
        s.sent += 1
        s.by_kind[kind] = s.by_kind.get(kind, 0) + 1
        if m.perfect:
            return [now]
        if m.loss > 0 and self._gen.random() < m.loss:
            s.lost += 1
            return []
        copies = 1
        if m.dup > 0 and self._gen.random() < m.dup:
            copies, s.duplicated = 2, s.duplicated + 1
        return [now + self._latency() for _ in range(copies)]

    def _latency(self) -> float:
        m = self.model
        return m.delay + (m.jitter * float(self._gen.random()) if m.jitter > 0 else 0.0)
