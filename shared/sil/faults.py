"""Link fault settings and the seeded drop / delay decisions of the SIL's network edge (sans-I/O).

`LinkFaults` is the immutable setting (loss, bursts, latency, cut); `FaultInjector` decides, per
packet and direction, whether it is dropped, from one seeded RNG, so a run is reproducible for a
given packet sequence. The socket that applies them lives in `sil.link.UdpLink`.

Threading: `FaultInjector.set(...)` swaps one immutable `LinkFaults`, so other threads may change
the settings at any time; `admit` is called by the one thread that owns the link.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, replace
from typing import Any

from shared.sil.errors import SilError


@dataclass(frozen=True)
class LinkFaults:
    """Fault settings, applied to both directions.

    loss: probability in [0, 1] that a packet is dropped (independently per packet).
    burst_prob: probability per packet in [0, 1] that a burst of losses starts.
    burst_len: packets dropped in a row once a burst starts (counted over both directions).
    latency_s: added one-way delay, >= 0 s, each direction.
    cut: drop everything both ways (a silent total link loss) until restored.
    """

    loss: float = 0.0
    burst_prob: float = 0.0
    burst_len: int = 0
    latency_s: float = 0.0
    cut: bool = False

    def __post_init__(self) -> None:
        for name in ("loss", "burst_prob"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v <= 1.0):
                raise SilError(f"LinkFaults.{name} must be a probability in [0, 1], got {v!r}")
        if not (isinstance(self.burst_len, int) and self.burst_len >= 0):
            raise SilError(f"LinkFaults.burst_len must be an int >= 0, got {self.burst_len!r}")
        if not (isinstance(self.latency_s, (int, float)) and 0.0 <= self.latency_s <= 60.0):
            raise SilError(f"LinkFaults.latency_s must be in [0, 60] s, got {self.latency_s!r}")


class FaultInjector:
    """Seeded drop / delay decisions (sans-I/O). One RNG for both directions."""

    def __init__(self, faults: LinkFaults | None = None, seed: int = 0) -> None:
        self._faults = faults or LinkFaults()
        self._rng = random.Random(seed)
        self._burst_left = 0
        self.dropped = {"tx": 0, "rx": 0}
        self.passed = {"tx": 0, "rx": 0}

    @property
    def faults(self) -> LinkFaults:
        return self._faults

    def set(self, **changes: Any) -> LinkFaults:
        """Change some settings (keywords of `LinkFaults`); returns the new settings."""
        try:
            self._faults = replace(self._faults, **changes)
        except TypeError as exc:
            raise SilError(f"unknown link fault setting in {sorted(changes)!r}: {exc}") from None
        return self._faults

    def start_burst(self, packets: int) -> None:
        """Drop the next `packets` packets (both directions together)."""
        if packets < 0:
            raise SilError(f"burst length must be >= 0 packets, got {packets!r}")
        self._burst_left = max(self._burst_left, int(packets))

    def admit(self, direction: str) -> bool:
        """True if a packet in `direction` ("tx" or "rx") gets through."""
        f = self._faults
        drop = f.cut
        if not drop and self._burst_left > 0:
            self._burst_left -= 1
            drop = True
        if not drop and f.burst_prob > 0.0 and f.burst_len > 0 and \
                self._rng.random() < f.burst_prob:
            self._burst_left = f.burst_len - 1
            drop = True
        if not drop and f.loss > 0.0 and self._rng.random() < f.loss:
            drop = True
        (self.dropped if drop else self.passed)[direction] += 1
        return not drop
