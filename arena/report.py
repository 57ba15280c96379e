"""``arena report``: one self-contained HTML page of what the leaderboard holds — the table,
mean reward with 95% CIs, reward distributions, steps and ammo, the cross-play heatmap,
training curves, and this project's figures beside the paper's."""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

import numpy as np
import pandas as pd

from arena.mixing import matrix
from arena.stats import by_algorithm, compare, summarise

# The paper's figures (PAPER.md): Fig. A2 mean and std over its 100 games; Table 3 one game.
PAPER = {
    "mappo": (75.12, 1.85, "76, 20, 48"),
    "maddpg": (59.60, 1.87, "–"),
    "ppo": (52.24, 2.10, "56, 35, 47"),
    "maa2c": (51.64, 8.59, "47, 44, 47"),
    "sac": (49.82, 5.15, "–"),
    "dqn": (31.34, 7.78, "36, 55, 47"),
    "a2c": (None, None, "−109, 165, 40"),
}


LEGEND = ("vs leader: mean difference to the leader on the same games with its paired "
          "bootstrap 95% CI; p: Wilcoxon signed-rank; ≈ not significantly different from the "
          "leader; W/T/L: games won, tied, lost against the leader; * privileged (reads "
          "object positions).")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
    _plt().close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def _img(uri: str, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="{uri}">'


def _bars(summary: pd.DataFrame) -> str:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.2))
    s = summary.iloc[::-1]
    err = np.vstack([s["mean"] - s["ci_low"], s["ci_high"] - s["mean"]])
    colors = ["0.6" if p else "C0" for p in s["privileged"]]
    ax.barh(s["entrant"], s["mean"], xerr=err, color=colors, capsize=3)
    ax.set_xlabel("mean reward (bars: 95% bootstrap CI; grey: privileged)")
    ax.grid(axis="x", alpha=0.3)
    return _png(fig)


def _distributions(rows: pd.DataFrame, order: list[str]) -> str:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.boxplot([rows.loc[rows["entrant"] == e, "reward"] for e in order], vert=False,
               tick_labels=order)
    ax.set_xlabel("reward per game")
    ax.grid(axis="x", alpha=0.3)
    return _png(fig)


def _steps_ammo(summary: pd.DataFrame) -> str:
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(8, 3))
    s = summary.iloc[::-1]
    a.barh(s["entrant"], s["steps"], color="C1")
    a.set_xlabel("steps per game")
    b.barh(s["entrant"], s["ammo_left"], color="C2")
    b.set_xlabel("ammo left per game")
    b.set_yticks([])
    return _png(fig)


def _curves(policies: Path) -> str | None:
    logs = sorted(Path(policies).glob("*_train_log.parquet"))
    if not logs:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for path in logs:
        log = pd.read_parquet(path).dropna(subset=["eval_mean"])
        ax.plot(log["env_steps"], log["eval_mean"], marker="o", ms=3,
                label=path.name.removesuffix("_train_log.parquet"))
    ax.set_ylim(-100, 100)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("evaluation mean reward")
    ax.grid(alpha=0.3)
    ax.legend()
    return _png(fig)


def _table(df: pd.DataFrame) -> str:
    return df.to_html(index=False, border=0, classes="t", float_format=lambda x: f"{x:.2f}",
                      na_rep="–")


def _leaderboard_frame(summary: pd.DataFrame, comparison: pd.DataFrame) -> pd.DataFrame:
    c = comparison.set_index("entrant")
    out = []
    for r in summary.itertuples():
        x = c.loc[r.entrant]
        out.append({
            "#": r.rank,
            "entrant": r.entrant + (" *" if r.privileged else ""),
            "games": r.games,
            "mean ± std": f"{r.mean:.2f} ± {r.std:.2f}",
            "95% CI": f"[{r.ci_low:.1f}, {r.ci_high:.1f}]",
            "IQM": f"{x['iqm']:.1f}",
            "kills": f"{100 * r.kill_rate:.0f}%",
            "steps": f"{r.steps:.1f}",
            "shots": f"{r.shots:.2f}",
            "ammo left": f"{r.ammo_left:.1f}",
            "vs leader [95% CI]": "leader" if x["leader"] else
            f"{x['diff']:+.1f} [{x['diff_low']:+.1f}, {x['diff_high']:+.1f}]"
            + ("" if x["significant"] else " ≈"),
            "p": "" if x["leader"] else f"{x['p']:.3f}",
            "W/T/L": f"{x['wins']}/{x['ties']}/{x['losses']}",
            "gap to oracle": f"{x['oracle_gap']:.1f}",
        })
    return pd.DataFrame(out)


def build_report(rows: pd.DataFrame, policies: Path | str, out: Path | str) -> Path:
    """Write ``out/index.html`` from the leaderboard rows; returns its path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sections, missing = [], []
    main = rows[(rows["kind"] != "mix") & (rows["action_mode"] == "greedy")]
    if main.empty:
        main = rows[rows["kind"] != "mix"]
    if main.empty:
        missing.append("no games of single entrants are stored: run <code>arena run</code>")
    else:
        scenario = main["scenario"].mode().iloc[0]
        main = main[main["scenario"] == scenario]
        summary = summarise(main)
        table = _leaderboard_frame(summary, compare(main))
        sections.append(("Leaderboard", f"<p>{main['run_id'].nunique()} run(s), scenario "
                         f"{html.escape(scenario)}, greedy actions. {LEGEND}</p>"
                         + _table(table)))
        seeds = by_algorithm(main)
        if not seeds.empty:
            sections.append(("Across training seeds", "<p>Algorithms with several files "
                             "(training seeds): the interval covers seeds and games "
                             "(two-level bootstrap).</p>" + _table(seeds)))
        order = list(summary["entrant"])
        sections.append(("Mean reward with 95% CI", _img(_bars(summary), "mean reward")))
        sections.append(("Reward per game", _img(_distributions(main, order), "rewards")))
        sections.append(("Steps and ammo", _img(_steps_ammo(summary), "steps and ammo")))
        ours = summary.set_index("entrant")
        paper = []
        for algo, (mean, std, game) in PAPER.items():
            mine = ours.loc[algo] if algo in ours.index else None
            paper.append({
                "algorithm": algo, "paper mean (Fig. A2)": mean, "paper std": std,
                "paper one game (Table 3: reward, steps, ammo)": game,
                "ours mean": None if mine is None else mine["mean"],
                "ours std": None if mine is None else mine["std"],
                "ours steps / ammo left": "–" if mine is None else
                f"{mine['steps']:.1f} / {mine['ammo_left']:.1f}",
            })
        sections.append(("This project beside the paper", "<p>The paper's figures are its own "
                         "claims on its own 100 games; ours come from the rows above.</p>"
                         + _table(pd.DataFrame(paper))))
    mixes = rows[rows["kind"] == "mix"]
    if mixes.empty:
        missing.append("no mixes are stored: run <code>arena mix --all</code>")
    else:
        from arena.table import matrix_png

        last = mixes[mixes["run_id"] == mixes["run_id"].max()]
        reward, kills = matrix(last, "reward"), matrix(last, "killed")
        png = out / "crossplay.png"
        matrix_png(reward, kills, png, f"cross-play, run {last['run_id'].iloc[0]}")
        uri = "data:image/png;base64," + base64.b64encode(png.read_bytes()).decode()
        sections.append(("Cross-play (mover x shooter)", _img(uri, "cross-play")))
    curves = _curves(Path(policies))
    if curves is None:
        missing.append(f"no training logs in {html.escape(str(policies))}")
    else:
        sections.append(("Training curves", _img(curves, "training curves")))
    body = "".join(f"<h2>{html.escape(t)}</h2>{c}" for t, c in sections)
    if missing:
        body += "<h2>Missing</h2><ul>" + "".join(f"<li>{m}</li>" for m in missing) + "</ul>"
    page = ("<!doctype html><html><head><meta charset='utf-8'><title>arena report</title>"
            "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
            "table.t{border-collapse:collapse;font-size:90%}table.t td,table.t th{padding:"
            "2px 8px;border-bottom:1px solid #ddd;text-align:right}img{max-width:100%}</style>"
            f"</head><body><h1>arena report</h1>{body}</body></html>")
    path = out / "index.html"
    path.write_text(page)
    return path
