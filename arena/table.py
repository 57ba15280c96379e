"""Rich tables of leaderboard summaries."""

from __future__ import annotations

import pandas as pd
from rich import box
from rich.table import Table

PRIVILEGED_NOTE = ("* privileged: reads object positions no policy sees; it marks the "
                   "ceiling, not a rival")


def _num(x: float, digits: int = 1) -> str:
    return "–" if pd.isna(x) else f"{x:.{digits}f}"


def leaderboard_table(summary: pd.DataFrame, title: str) -> Table:
    """The per-entrant table: rank, games, mean ± std, 95% CI, median, kills, steps, ammo."""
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
            style=style,
        )
    if privileged:
        table.caption = PRIVILEGED_NOTE
        table.caption_justify = "left"
    return table
