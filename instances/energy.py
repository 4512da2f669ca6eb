"""Energy models that produce the per-epoch tables e0(l1, l2) and e1(l1, l2) (MODEL.md 1).

An epoch spent moving from ``l1`` to ``l2`` (or hovering, ``l1 == l2``) costs
``e0[l1, l2] + e1[l1, l2] * load`` Wh, where ``load`` is the payload weight carried.
Every formulation reads only these two tables.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .instance import FloatArray


class EnergyModel(Protocol):
    """What every energy model offers: a name and parameters for the instance file, and the
    tables. ``capacity`` and ``epoch_minutes`` matter to models that are not linear in the load
    or that depend on the time a move may take (the rotorcraft model); others ignore them."""

    name: str

    def parameters(self) -> dict[str, float]:
        """The parameters as stored in an instance file."""
        ...

    def tables(self, distance: FloatArray, is_depot: np.ndarray, empty_weight: float,
               capacity: float = 0.0, epoch_minutes: float = 10.0
               ) -> tuple[FloatArray, FloatArray]:
        """``(e0, e1)`` in Wh and Wh/kg for a distance matrix (km); zero on a depot's diagonal."""
        ...

#: The paper's consumption: 3.125 Wh per km per kg of total weight.
PAPER_EPSILON = 3.125


@dataclass(frozen=True)
class PaperEnergy:
    """The paper's linear model: ``e0 = ε·d·W``, ``e1 = ε·d`` with ``d = max(v, h)``.

    Parameters
    ----------
    epsilon
        Wh per km per kg of total weight (paper: 3.125).
    hover_km
        h, the hover-equivalent distance of one airborne epoch: an airborne epoch never costs
        less than flying ``h`` km, so hovering is never free (the paper's footnote ``e(l,l) > 0``)
        and shuttling between two locations is never cheaper than hovering.
    """

    epsilon: float = PAPER_EPSILON
    hover_km: float = 0.5

    name = "paper"

    def parameters(self) -> dict[str, float]:
        """The parameters as stored in an instance file."""
        return {"epsilon": self.epsilon, "hover_km": self.hover_km}

    def tables(
        self, distance: FloatArray, is_depot: np.ndarray, empty_weight: float,
        capacity: float = 0.0, epoch_minutes: float = 10.0,
    ) -> tuple[FloatArray, FloatArray]:
        """Return ``(e0, e1)`` for the given distance matrix (km) and depot mask (the model is
        linear in the load and per epoch, so ``capacity`` and ``epoch_minutes`` do not matter).

        Staying grounded at a depot (the diagonal entry of a depot) costs nothing.
        """
        d = np.maximum(distance, self.hover_km)
        e1 = self.epsilon * d
        e0 = e1 * empty_weight
        idx = np.flatnonzero(is_depot)
        e0[idx, idx] = 0.0
        e1[idx, idx] = 0.0
        return e0, e1
