"""Rich tables of leaderboard summaries."""

from __future__ import annotations

import numpy as np
import pandas as pd
from rich import box
from rich.table import Table

PRIVILEGED_NOTE = ("* privileged: reads object positions no policy sees; it marks the "
                   "ceiling, not a rival")


def _num(x: float, digits: int = 1) -> str:
    return "–" if pd.isna(x) else f"{x:.{digits}f}"


SIGNIFICANCE_NOTE = ("vs leader: mean difference on the same games \\[paired bootstrap 95% CI]; "
                     "≈ not significantly different (CI holds 0 or Wilcoxon p ≥ 0.05)")


def leaderboard_table(summary: pd.DataFrame, title: str,
                      comparison: pd.DataFrame | None = None) -> Table:
    """The per-entrant table: rank, games, mean ± std, 95% CI, median, kills, steps, ammo,
    and with ``comparison`` (``stats.compare``) the paired difference to the leader."""
    table = Table(title=title, title_justify="left", header_style="bold", box=box.SIMPLE_HEAD,
                  pad_edge=False, padding=(0, 1), collapse_padding=True)
    table.add_column("#", justify="right")
    table.add_column("entrant", min_width=10)
    table.add_column("n", justify="right")
    table.add_column("mean ± std", justify="right", no_wrap=True)
    table.add_column("95% CI", justify="right", no_wrap=True)
    table.add_column("med", justify="right")
    table.add_column("kill", justify="right")
    table.add_column("steps", justify="right")
    table.add_column("shots", justify="right")
    table.add_column("ammo", justify="right")
    vs = {} if comparison is None else comparison.set_index("entrant").to_dict("index")
    if vs:
        table.add_column("vs leader", justify="right", no_wrap=True)
        table.add_column("p", justify="right")
    privileged = False
    for row in summary.itertuples():
        style = None
        name = row.entrant
        if row.privileged:
            privileged = True
            name = f"{name}*"
            style = "dim italic"
        elif row.kind == "builtin":
            style = "dim"
        extra = []
        if vs:
            c = vs.get(row.entrant)
            if c is None:
                extra = ["–", "–"]
            elif c["leader"]:
                extra = ["leader", ""]
            else:
                mark = "" if c["significant"] else "≈ "
                extra = [f"{mark}{c['diff']:+.1f} [{c['diff_low']:+.1f}, {c['diff_high']:+.1f}]"
                         .replace("[", "\\[", 1), f"{c['p']:.3f}"]
        table.add_row(
            str(row.rank),
            name,
            str(row.games),
            f"{_num(row.mean)} ± {_num(row.std)}",
            f"[{_num(row.ci_low)}, {_num(row.ci_high)}]".replace("[", "\\[", 1),
            _num(row.median),
            f"{100 * row.kill_rate:.0f}%",
            _num(row.steps),
            _num(row.shots, 2),
            _num(row.ammo_left),
            *extra,
            style=style,
        )
    notes = ([PRIVILEGED_NOTE] if privileged else []) + ([SIGNIFICANCE_NOTE] if vs else [])
    if notes:
        table.caption = "\n".join(notes)
        table.caption_justify = "left"
    return table


def _colour(x: float, lo: float, hi: float) -> str:
    """Red (worst) to yellow to green (best), for a value within [lo, hi]."""
    t = 0.5 if hi <= lo else (x - lo) / (hi - lo)
    r, g = (255, int(510 * t)) if t < 0.5 else (int(510 * (1 - t)), 255)
    return f"#{r:02x}{g:02x}40"


def matrix_table(reward: pd.DataFrame, kills: pd.DataFrame, title: str) -> Table:
    """Mover (rows) x shooter (columns): mean reward and kill rate, coloured; the best cell
    of each row is marked ``<`` and of each column ``^``."""
    table = Table(title=title, title_justify="left", header_style="bold", box=box.SIMPLE_HEAD,
                  caption="rows: mover · columns: shooter · cell: mean reward, kill rate · "
                  "< best in its row · ^ best in its column", caption_justify="left")
    table.add_column("mover \\ shooter", style="bold")
    for col in reward.columns:
        table.add_column(str(col), justify="right")
    finite = reward.stack().dropna()
    lo, hi = (float(finite.min()), float(finite.max())) if len(finite) else (0.0, 1.0)
    row_best = reward.idxmax(axis=1)
    col_best = reward.idxmax(axis=0)
    for mover in reward.index:
        cells = []
        for shooter in reward.columns:
            v = reward.loc[mover, shooter]
            if pd.isna(v):
                cells.append("–")
                continue
            marks = ("<" if row_best[mover] == shooter else " ") + (
                "^" if col_best[shooter] == mover else " ")
            k = kills.loc[mover, shooter]
            cells.append(f"[{_colour(v, lo, hi)}]{v:6.1f} {100 * k:3.0f}%[/]{marks}")
        table.add_row(str(mover), *cells)
    return table


def matrix_png(reward: pd.DataFrame, kills: pd.DataFrame, path, title: str) -> None:
    """The cross-play matrix as a heatmap picture, best of each row and column marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    values = reward.to_numpy(dtype=float)
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * values.shape[1], 1.2 + 0.8 * values.shape[0]),
                           dpi=120)
    im = ax.imshow(values, cmap="RdYlGn", aspect="auto")
    ax.set_xticks(range(values.shape[1]), [str(c) for c in reward.columns])
    ax.set_yticks(range(values.shape[0]), [str(i) for i in reward.index])
    ax.set_xlabel("shooter")
    ax.set_ylabel("mover")
    row_best = reward.idxmax(axis=1)
    col_best = reward.idxmax(axis=0)
    for i, mover in enumerate(reward.index):
        for j, shooter in enumerate(reward.columns):
            v = values[i, j]
            if np.isnan(v):
                continue
            marks = ("<" if row_best[mover] == shooter else "") + (
                "^" if col_best[shooter] == mover else "")
            ax.text(j, i, f"{v:.1f}{marks}\n{100 * kills.loc[mover, shooter]:.0f}% kills",
                    ha="center", va="center", fontsize=8)
    fig.colorbar(im, ax=ax, label="mean reward")
    ax.set_title(title + "\n< best in row, ^ best in column", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def algorithm_table(by_algo: pd.DataFrame, title: str) -> Table:
    """Algorithms with several training seeds: mean of seed means, interval over seeds and
    games (``stats.by_algorithm``)."""
    table = Table(title=title, title_justify="left", header_style="bold", box=box.SIMPLE_HEAD,
                  caption="95% CI from a two-level bootstrap: seeds, then games",
                  caption_justify="left")
    for col in ("algorithm", "seeds", "games", "mean", "95% CI", "seed means"):
        table.add_column(col, justify="left" if col in ("algorithm", "seed means") else "right")
    for r in by_algo.itertuples():
        table.add_row(r.algorithm, str(r.seeds), str(r.games), f"{r.mean:.1f}",
                      f"\\[{r.ci_low:.1f}, {r.ci_high:.1f}]", r.seed_means)
    return table
