"""The fleet-size experiment: the smallest fleet that reaches a target satisfaction θ*, with
multiservice UAVs against a single-service fleet, decided by proofs only.

A **multiservice** fleet of ``N`` UAVs flies the ``flexible`` policy. A **single-service** fleet
of ``N`` is ``a`` coverage UAVs (a radio; coverage and relay) and ``N − a`` monitoring UAVs (a
camera and the radio they need to send their own video; monitoring only), the ``fixed`` policy's
mission-restricted classes (MODEL.md 1); either kind may carry packs. Every split ``a = 0..N`` is
solved. A fleet size is

- **sufficient** when some solve's checked plan has ``θ ≥ θ*``;
- **insufficient** when every solve (every split) is proven unable: its column generation bound on
  ``J ≥ θ`` is below θ*, or it is proven infeasible;
- **undecided** otherwise — never guessed.
"""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from instances.scenario import DEFAULT_SEED

from .tasks import Task

NAME = "fleet-size"
KINDS = ("multiservice", "single-service")


def single_service_classes(coverage: int, monitoring: int) -> str:
    """The ``--classes`` text of a single-service fleet."""
    return f"radio:coverage/relay={coverage},radio+camera:monitoring={monitoring}"


def fleet_tasks(instance: str, fleets: Sequence[int], *, seeds: int = 1,
                time_limit: float | None = None, work_limit: int | None = None) -> list[Task]:
    """Column generation solves of both kinds for every fleet size (and split)."""
    out: list[Task] = []
    for seed in range(DEFAULT_SEED, DEFAULT_SEED + seeds):
        for n in fleets:
            out.append(Task(NAME, instance, n, "cg", "flexible", "", seed, "", time_limit,
                            work_limit))
            for a in range(n + 1):
                out.append(Task(NAME, instance, n, "cg", "fixed", "", seed, "", time_limit,
                                work_limit, single_service_classes(a, n - a)))
    return out


def kind_of(row: pd.Series) -> str:
    """``multiservice`` or ``single-service``."""
    return "single-service" if row["policy"] == "fixed" else "multiservice"


def decide(df: pd.DataFrame, target: float) -> pd.DataFrame:
    """One row per (seed, kind, fleet size): ``decision`` (sufficient, insufficient, undecided),
    the best θ of a checked plan and the largest bound over the splits."""
    rows = []
    d = df.copy()
    d["kind"] = d.apply(kind_of, axis=1)
    for (seed, kind, n), g in d.groupby(["seed", "kind", "uavs"], sort=True):
        feasible = g["feasible"].fillna(False).astype(bool)
        best = g.loc[feasible, "theta"].max() if feasible.any() else float("nan")
        proven_low = (g["status"] == "infeasible") | (g["bound"].notna()
                                                       & (g["bound"] < target - 1e-9))
        if feasible.any() and best >= target - 1e-9:
            decision = "sufficient"
        elif proven_low.all():
            decision = "insufficient"
        else:
            decision = "undecided"
        bound = g["bound"].max() if g["bound"].notna().any() else float("nan")
        rows.append({"seed": seed, "kind": kind, "uavs": n, "target": target,
                     "decision": decision, "best_theta": best, "bound": bound,
                     "solves": len(g)})
    return pd.DataFrame(rows)


def smallest_sufficient(decisions: pd.DataFrame) -> dict[tuple[int, str], int | None]:
    """Per (seed, kind): the smallest fleet decided sufficient (None if none is)."""
    out: dict[tuple[int, str], int | None] = {}
    for (seed, kind), g in decisions.groupby(["seed", "kind"]):
        ok = g.loc[g["decision"] == "sufficient", "uavs"]
        out[(int(seed), str(kind))] = int(ok.min()) if len(ok) else None
    return out


def fleet_figure(decisions: pd.DataFrame, title: str, stem: str) -> list[str]:
    """Best θ (markers: filled sufficient, hollow otherwise) and the largest bound (line) per
    fleet size and kind, with the targets; ``STEM.png`` and ``STEM.svg``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    d0 = decisions[decisions["target"] == decisions["target"].min()]
    for i, kind in enumerate(KINDS):
        g = d0[d0["kind"] == kind].groupby("uavs", as_index=False).mean(numeric_only=True)
        ax.plot(g["uavs"], g["bound"], "-", color=f"C{i}", label=f"{kind}: bound on J")
        ax.plot(g["uavs"], g["best_theta"], "o", color=f"C{i}", label=f"{kind}: best θ")
    for t in sorted(decisions["target"].unique()):
        ax.axhline(t, color="k", ls=":", lw=0.8)
        dt = decisions[decisions["target"] == t]
        for kind, g in dt.groupby("kind"):
            ok = g.loc[g["decision"] == "sufficient", "uavs"]
            if len(ok):
                ax.annotate(f"{kind} θ*={t:g}: N={int(ok.min())}", (ok.min(), t), fontsize=7,
                            xytext=(4, 4), textcoords="offset points")
    ax.set(xlabel="UAVs", ylabel="satisfaction", title=title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    out = []
    for ext in ("png", "svg"):
        fig.savefig(f"{stem}.{ext}")
        out.append(f"{stem}.{ext}")
    plt.close(fig)
    return out
