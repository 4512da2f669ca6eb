"""What a plan's sorties would use under the exact rotary-wing model, and the battery they keep.

This sits beside the checker, not inside it (the checker imports no solver; the exact model
needs IPOPT for its best speeds). The checker judges a plan against the instance's tables; this
report re-prices every sortie leg by leg with :meth:`RotorcraftEnergy.move_energy` at the
sortie's load (equipment and packs, carried until the depot), so that a plan made on the paper's
linear tables can be judged flyable or not (``docs/energy.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

from instances import Instance
from instances.rotorcraft import RotorcraftEnergy

from .plan import Plan


@dataclass(frozen=True)
class SortieEnergy:
    """One sortie: the energy of the instance's tables, the exact model's, and the margin
    ``battery − exact`` (negative: the battery runs out)."""

    uav: int
    index: int
    depart: int
    land: int
    load_kg: float
    table_wh: float
    exact_wh: float
    margin_wh: float

    @property
    def flyable(self) -> bool:
        """Whether the battery suffices under the exact model."""
        return self.margin_wh >= -1e-9


def energy_report(inst: Instance, plan: Plan, model: RotorcraftEnergy) -> list[SortieEnergy]:
    """Every sortie with an airborne leg, priced by the instance's tables and by ``model``."""
    epoch_s = 60.0 * inst.epoch_minutes
    out = []
    for d, u in enumerate(plan.uavs):
        for j, s in enumerate(u.sorties):
            locs = s.locations()
            load = s.load(inst)
            exact = sum(model.move_energy(float(inst.distance[a, b]), inst.empty_weight + load,
                                          epoch_s) for a, b in zip(locs[:-1], locs[1:]))
            out.append(SortieEnergy(d, j, s.start_epoch, s.end_epoch, load, s.energy(inst),
                                    float(exact), float(inst.battery - exact)))
    return out


def summary(rows: list[SortieEnergy], battery: float) -> str:
    """A readable table of the report and its worst margin."""
    lines = [f"energy under the rotorcraft model (battery {battery:g} Wh):",
             "  uav sortie  epochs  load kg  tables Wh  exact Wh  margin Wh"]
    for r in rows:
        flag = "" if r.flyable else "  NOT FLYABLE"
        lines.append(f"  {r.uav:3d} {r.index:6d}  {r.depart:2d}..{r.land:<2d}  {r.load_kg:7.2f}  "
                     f"{r.table_wh:9.2f}  {r.exact_wh:8.2f}  {r.margin_wh:9.2f}{flag}")
    if rows:
        worst = min(rows, key=lambda r: r.margin_wh)
        bad = sum(not r.flyable for r in rows)
        lines.append(f"  worst margin {worst.margin_wh:.2f} Wh (UAV {worst.uav}, sortie "
                     f"{worst.index}); {bad} of {len(rows)} sorties not flyable")
    return "\n".join(lines)
