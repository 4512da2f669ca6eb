"""The paper's three-panel figure of an experiment's table: performance (θ, φ per mission, and
the bound on J where the method proves one),
payload (radio, camera, deliveries as fractions of C) and energy (battery charges) against the
fleet size, one series per method, policy, setting and variant."""

from __future__ import annotations

from pathlib import Path

import pandas as pd


def _series(r: pd.Series) -> str:
    parts = [r["method"], r["policy"], r["setting"], r["variant"]]
    return " ".join(str(p) for p in parts if isinstance(p, str) and p)


def experiment_figure(df: pd.DataFrame, title: str, stem: str | Path) -> list[Path]:
    """Draw the figure into ``STEM.png`` and ``STEM.svg``; returns the files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = df.copy()
    d["series"] = d.apply(_series, axis=1)
    d = d.groupby(["series", "uavs"], as_index=False).mean(numeric_only=True)
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.5))
    names = sorted(d["series"].unique())
    cmap = plt.get_cmap("tab10")
    width = 0.8 / max(1, len(names))
    for i, s in enumerate(names):
        g = d[d["series"] == s].sort_values("uavs")
        col = cmap(i % 10)
        a.plot(g["uavs"], g["theta"], "o-", color=col, label=f"{s}: θ")
        if g["bound"].notna().any():   # a proven bound on J (≥ θ) where the method gives one
            a.plot(g["uavs"], g["bound"], "s-", color=col, alpha=0.35, lw=2.5,
                   label=f"{s}: bound on J")
        a.plot(g["uavs"], g["phi_coverage"], "^:", color=col, alpha=0.7)
        a.plot(g["uavs"], g["phi_monitoring"], "v--", color=col, alpha=0.7)
        x = g["uavs"] + (i - (len(names) - 1) / 2) * width
        bottom = 0
        for part, hatch in (("payload_radio", ""), ("payload_camera", "//"),
                            ("payload_deliveries", "..")):
            b.bar(x, g[part], width, bottom=bottom, color=col, hatch=hatch, edgecolor="k",
                  lw=0.3, label=f"{s}: {part.split('_')[1]}" if i == 0 or part ==
                  "payload_radio" else None)
            bottom = bottom + g[part]
        c.plot(g["uavs"], g["energy_charges"], "o-", color=col, label=s)
    a.set(xlabel="UAVs", ylabel="satisfaction", title="performance (θ solid, φ cov ▲ mon ▼)")
    b.set(xlabel="UAVs", ylabel="payload / C", title="payload: radio, camera //, deliveries ..")
    c.set(xlabel="UAVs", ylabel="battery charges", title="energy used")
    a.legend(fontsize=7)
    c.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    out = []
    for ext in ("png", "svg"):
        p = Path(f"{stem}.{ext}")
        fig.savefig(p)
        out.append(p)
    plt.close(fig)
    return out
