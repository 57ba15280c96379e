"""The ``arena`` command line: thin commands over plain functions."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table
from typer.exceptions import TyperException

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Seeded ViZDoom tournaments for ONNX policies; every game kept in a Parquet "
    "leaderboard.",
)
# Redirected output gets a fixed width wide enough for every table, instead of Rich's 80.
out = Console(width=None if sys.stdout.isatty() else 120)
err = Console(stderr=True, highlight=False, soft_wrap=True)

MAX_GAMES = 1_000_000
DEFAULT_SEED = 100_000  # the episodes PAPER.md measured Basic on
MAX_SEED = 2**32 - 1


class UserError(Exception):
    """Ends the command with one line on stderr and exit code 1."""


def _fail(message: str) -> None:
    raise UserError(message)


LeaderboardDir = Annotated[
    Path, typer.Option("--leaderboard", "-l", help="Leaderboard directory (or one run file).")
]
ScenarioFilter = Annotated[str | None, typer.Option(help="Only this scenario.")]
RunFilter = Annotated[str | None, typer.Option("--run", help="Only this run id (or a prefix).")]
EntrantFilter = Annotated[str | None, typer.Option("--entrant", help="Only this entrant.")]


def _summary_tables(df, title: str) -> list[Table]:
    from arena.stats import by_algorithm, compare, summarise
    from arena.table import algorithm_table, leaderboard_table

    tables = []
    for (scenario, mode), rows in df.groupby(["scenario", "action_mode"], sort=True):
        runs = rows["run_id"].nunique()
        head = f"{title} · {scenario} · {mode} · {runs} run{'s' if runs != 1 else ''}"
        comparison = compare(rows) if rows["entrant"].nunique() > 1 else None
        tables.append(leaderboard_table(summarise(rows), head, comparison))
        seeds = by_algorithm(rows)
        if not seeds.empty:
            tables.append(algorithm_table(seeds, f"{head} · algorithms across training seeds"))
    return tables


ResumeOpt = Annotated[str | None, typer.Option(
    "--resume", help="Finish the interrupted run RUN_ID (the same command resumes the "
    "latest matching one by itself).", show_default=False)]
NewOpt = Annotated[bool, typer.Option(
    "--new", help="Start a new run even if an interrupted one plays the same games.")]


@app.command()
def run(
    files: Annotated[list[str] | None, typer.Argument(
        help="Policy files (.onnx). Joint files play alone; a mover and a shooter with the "
        "same arena.algo pair up into one entrant.", show_default=False)] = None,
    games: Annotated[int, typer.Option(help="Games each entrant plays.")] = 100,
    seed: Annotated[int, typer.Option(
        help="Base seed S: game i is the ViZDoom episode of seed S + i (runs with seeds "
        "less than --games apart share games).")] = DEFAULT_SEED,
    scenario: Annotated[str, typer.Option(help="Scenario name (see scenarios/).")] = "basic",
    workers: Annotated[int | None, typer.Option(
        help="Worker processes, each pinned to a core. [default: all cores]",
        show_default=False)] = None,
    stochastic: Annotated[bool, typer.Option(
        "--stochastic", help="Sample actions from the policy (seeded from S, i, entrant) "
        "instead of argmax. q_values policies stay greedy.")] = False,
    builtins: Annotated[bool, typer.Option(
        "--builtins/--no-builtins", help="Add the built-ins random and oracle "
        "(privileged), which bound the table.")] = True,
    leaderboard: LeaderboardDir = Path("leaderboard"),
    resume: ResumeOpt = None,
    new: NewOpt = False,
) -> None:
    """Play every entrant the FILES make on the same seeded games; store a run; print it.

    Finished games reach the leaderboard while the run goes: an interrupted run (Ctrl-C,
    kill, power cut) keeps them, and the same command plays only the missing ones."""
    from arena.entrants import BUILTINS
    from arena.tournament import build_entrants

    workers = _check_run_options(games, seed, workers)
    specs = build_entrants(files or [], BUILTINS if builtins else (), scenario)
    result = _play(specs, games, seed, scenario, workers, stochastic, leaderboard,
                   _resume_mode(resume, new))
    for table in _summary_tables(result.rows, f"run {result.run_id}"):
        out.print(table)
    _report_forfeits(result.rows)
    _report_failures(result, specs)


def _resume_mode(resume: str | None, new: bool) -> str | bool:
    if resume is not None and new:
        _fail("--resume and --new exclude each other")
    return resume if resume is not None else not new


def _report_forfeits(rows) -> None:
    """Entrants whose policy output NaN or inf: how many games they forfeited, and why."""
    if "forfeit" not in rows:
        return
    forfeited = rows[rows["forfeit"].notna()]
    for entrant, games in forfeited.groupby("entrant", sort=True):
        err.print(f"warning: {entrant} forfeited {len(games)} of "
                  f"{int((rows['entrant'] == entrant).sum())} games (it stood still for the "
                  f"rest of each): {games['forfeit'].iloc[0]}", markup=False)


def _report_failures(result, specs) -> None:
    """Games that could not be played (their worker or engine died on every attempt)."""
    if not result.failures:
        return
    err.print(f"warning: {len(result.failures)} games could not be played and are not in the "
              "leaderboard:", markup=False)
    for f in result.failures:
        err.print(f"  {specs[f.entrant].name} game {f.game} (seed {f.seed}): "
                  f"{f.reason}", markup=False)


def _check_run_options(games: int, seed: int, workers: int | None) -> int:
    """Validate --games, --seed, --workers; the worker count to use."""
    from arena.runner import available_cores

    cores = len(available_cores())
    workers = cores if workers is None else workers
    if not 1 <= games <= MAX_GAMES:
        _fail(f"--games must be from 1 to {MAX_GAMES}, got {games}")
    if not 0 <= seed <= MAX_SEED - games + 1:
        _fail(f"--seed must be from 0 to {MAX_SEED - games + 1} (engine seeds S..S+games-1 "
              f"must fit 32 bits), got {seed}")
    if not 1 <= workers <= cores:
        _fail(f"--workers must be from 1 to {cores} (the cores this process may use), "
              f"got {workers}")
    return workers


def _play(specs, games, seed, scenario, workers, stochastic, leaderboard, resume=True):
    """Play and store a run with a progress bar; the RunResult."""
    from arena.tournament import run_tournament

    workers = min(workers, len(specs) * games)
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TextColumn("{task.fields[last]}"), console=err,
                  transient=True) as progress:
        task = progress.add_task(f"{len(specs)} entrants × {games} games", total=len(specs) * games,
                                 last="")

        def advance(result):
            spec = specs[result.entrant]
            progress.update(task, advance=1,
                            last=f"{spec.name} game {result.game}: {result.record.reward:+.0f}")

        result = run_tournament(specs, games, seed, scenario=scenario, workers=workers,
                                stochastic=stochastic, leaderboard=leaderboard,
                                on_result=advance, resume=resume)
    resumed = (f" ({result.resumed} of them from the interrupted run, resumed)"
               if result.resumed else "")
    err.print(f"{len(result.rows)} games stored in {result.path}{resumed}")
    return result


PolicyDir = Annotated[Path, typer.Option("--policies", "-p",
                                         help="Folder the names are looked up in.")]


@app.command()
def mix(
    mover: Annotated[str | None, typer.Option(
        help="The mover: an arena.algo in --policies, a path, or a built-in (random, "
        "oracle). A joint policy plays the mover by its marginal.", show_default=False)] = None,
    shooter: Annotated[str | None, typer.Option(
        help="The shooter, named the same way.", show_default=False)] = None,
    all_: Annotated[bool, typer.Option(
        "--all", help="Every mover against every shooter (files, joint marginals, random), "
        "shown as a matrix.")] = False,
    png: Annotated[Path | None, typer.Option(
        help="With --all: also write the matrix as a heatmap picture.",
        show_default=False)] = None,
    policies: PolicyDir = Path("policies"),
    games: Annotated[int, typer.Option(help="Games each mix plays.")] = 100,
    seed: Annotated[int, typer.Option(help="Base seed S (game i is engine seed S + i).")] = (
        DEFAULT_SEED),
    scenario: Annotated[str, typer.Option(help="Scenario name.")] = "basic",
    workers: Annotated[int | None, typer.Option(
        help="Worker processes. [default: all cores]", show_default=False)] = None,
    stochastic: Annotated[bool, typer.Option("--stochastic", help="Sample actions.")] = False,
    leaderboard: LeaderboardDir = Path("leaderboard"),
    resume: ResumeOpt = None,
    new: NewOpt = False,
) -> None:
    """Play a mover of one algorithm with a shooter of another (kind mix), or --all of them."""
    from arena.mixing import all_mixes, discover, matrix, mix_entrant, resolve
    from arena.scenarios import load_scenario
    from arena.table import matrix_png, matrix_table

    load_scenario(scenario)
    if all_ == (mover is not None or shooter is not None):
        _fail("give --mover and --shooter, or --all")
    if not all_ and (mover is None or shooter is None):
        _fail("a mix needs both --mover and --shooter")
    if png is not None and not all_:
        _fail("--png goes with --all")
    workers = _check_run_options(games, seed, workers)
    found = discover(policies)
    if all_:
        for refused in found.refused:
            err.print(f"warning: skipping {refused}", markup=False)
        specs, skipped = all_mixes(found.infos, scenario)
        for reason in skipped:
            err.print(f"warning: not mixed: {reason}", markup=False)
    else:
        specs = [mix_entrant(resolve(mover, "mover", found.infos),
                             resolve(shooter, "shooter", found.infos), scenario)]
    result = _play(specs, games, seed, scenario, workers, stochastic, leaderboard,
                   _resume_mode(resume, new))
    _report_forfeits(result.rows)
    _report_failures(result, specs)
    if not all_:
        for table in _summary_tables(result.rows, f"mix run {result.run_id}"):
            out.print(table)
        return
    reward, kills = matrix(result.rows, "reward"), matrix(result.rows, "killed")
    title = f"cross-play, {games} games from seed {seed}, run {result.run_id}"
    out.print(matrix_table(reward, kills, title))
    if png is not None:
        matrix_png(reward, kills, png, title)
        err.print(f"heatmap written to {png}")


@app.command()
def record(
    entrant: Annotated[str, typer.Argument(
        help="Who plays: an entrant of --policies (mappo, ppo, ...), MOVER+SHOOTER, a "
        "joint .onnx file, random or oracle.", show_default=False)],
    out: Annotated[Path, typer.Option(help="The animation, .gif or .mp4.",
                                      show_default=False)],
    seed: Annotated[int, typer.Option(help="Engine seed of the episode (game i of a run "
                                      "with base seed S is S + i).")] = DEFAULT_SEED,
    policies: PolicyDir = Path("policies"),
    stochastic: Annotated[bool, typer.Option("--stochastic", help="Sample actions.")] = False,
) -> None:
    """Record one game as a GIF or MP4 with each step's action overlaid, and a PNG strip of frames
    along the game marking when it moved, shot and hit (written as OUT_strip.png)."""
    from arena.mixing import find_entrant
    from arena.recording import WRITERS, record_game, write_strip

    if out.suffix.lower() not in WRITERS:
        _fail(f"{out}: recordings are written as {' or '.join(WRITERS)}")
    if not 0 <= seed <= MAX_SEED:
        _fail(f"--seed must be from 0 to {MAX_SEED}, got {seed}")
    spec = find_entrant(entrant, policies)
    steps, rec = record_game(spec, seed, stochastic=stochastic)
    out.parent.mkdir(parents=True, exist_ok=True)
    WRITERS[out.suffix.lower()](steps, out)
    strip = out.with_name(f"{out.stem}_strip.png")
    write_strip(steps, strip, f"{spec.display_name}, seed {seed}: reward {rec.reward:+.0f}, "
                f"{rec.steps} steps, {rec.shots} shots, {'kill' if rec.killed else 'no kill'}")
    err.print(f"{spec.display_name}, seed {seed}: reward {rec.reward:+.0f} in {rec.steps} "
              f"steps; wrote {out} ({len(steps)} frames) and {strip}")


@app.command()
def report(
    out: Annotated[Path, typer.Option(help="Folder of the report (index.html).")] = Path(
        "report"),
    leaderboard: LeaderboardDir = Path("leaderboard"),
    policies: PolicyDir = Path("policies"),
    scenario: ScenarioFilter = None,
    run: RunFilter = None,
) -> None:
    """One self-contained HTML page of what is stored: table, CIs, distributions, steps and
    ammo, cross-play heatmap, training curves, and our figures beside the paper's."""
    from arena.report import build_report
    from arena.store import load_leaderboard

    if not leaderboard.exists():
        _fail(f"{leaderboard}: no such leaderboard (run 'arena run' first)")
    rows = load_leaderboard(leaderboard, scenario=scenario, run=run)
    if rows.empty:
        _fail(f"{leaderboard}: no stored games match")
    err.print(f"report written to {build_report(rows, policies, out)}")


@app.command(name="list")
def list_policies(policies: PolicyDir = Path("policies")) -> None:
    """Every policy file in the folder: role, algorithm, frame skip, observation, card score."""
    from arena.mixing import card_score, discover

    if not policies.is_dir():
        _fail(f"{policies}: no such folder")
    found = discover(policies)
    table = Table(title=f"policies in {policies}", title_justify="left", header_style="bold")
    for col in ("file", "role", "algo", "frame skip", "observation", "output", "card score"):
        table.add_column(col, justify="right" if col in ("frame skip", "card score") else "left")
    for info in found.infos:
        score = card_score(policies, info.algo)
        obs = info.obs
        table.add_row(Path(info.path).name, info.role, info.algo, str(info.frame_skip),
                      f"{obs.channels}x{obs.height}x{obs.width} of {obs.screen[0]}x"
                      f"{obs.screen[1]}", info.output, "–" if score is None else f"{score:.2f}")
    out.print(table)
    for refused in found.refused:
        err.print(f"refused: {refused}", markup=False)


@app.command(name="leaderboard")
def leaderboard_cmd(
    leaderboard: LeaderboardDir = Path("leaderboard"),
    scenario: ScenarioFilter = None,
    run: RunFilter = None,
    entrant: EntrantFilter = None,
) -> None:
    """The table of every stored game, per entrant (filter by scenario, run, entrant)."""
    from arena.store import load_leaderboard

    if not leaderboard.exists():
        _fail(f"{leaderboard}: no such leaderboard (run 'arena run' first)")
    df = load_leaderboard(leaderboard, scenario=scenario, run=run, entrant=entrant)
    if df.empty:
        _fail(f"{leaderboard}: no stored games match")
    for table in _summary_tables(df, "leaderboard"):
        out.print(table)


EXPORT_FORMATS = (".parquet", ".csv", ".json")


@app.command()
def export(
    destination: Annotated[Path, typer.Argument(help="OUT.parquet, OUT.csv or OUT.json.",
                                                show_default=False)],
    leaderboard: LeaderboardDir = Path("leaderboard"),
    scenario: ScenarioFilter = None,
    run: RunFilter = None,
    entrant: EntrantFilter = None,
) -> None:
    """Write the stored per-game rows (filtered) to Parquet, CSV or JSON."""
    from arena.store import load_leaderboard

    suffix = destination.suffix.lower()
    if suffix not in EXPORT_FORMATS:
        _fail(f"{destination}: unknown format {suffix or '(none)'}; use "
              f"{', '.join(EXPORT_FORMATS)}")
    if not leaderboard.exists():
        _fail(f"{leaderboard}: no such leaderboard (run 'arena run' first)")
    df = load_leaderboard(leaderboard, scenario=scenario, run=run, entrant=entrant)
    destination.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".parquet":
        df.to_parquet(destination, index=False)
    elif suffix == ".csv":
        df.to_csv(destination, index=False)
    else:
        df.to_json(destination, orient="records", date_format="iso", indent=1)
    err.print(f"{len(df)} rows written to {destination}")


@app.command()
def inspect(
    files: Annotated[list[Path], typer.Argument(help="Policy files to check.",
                                                show_default=False)],
) -> None:
    """Check policy files by contract v1 and show what they declare."""
    from arena.policy import ContractError, load_policy

    failed = 0
    for path in files:
        try:
            info = load_policy(path).info
        except ContractError as e:
            err.print(f"refused: {e}", markup=False)
            failed += 1
            continue
        table = Table(title=f"{path}", title_justify="left", show_header=False)
        table.add_column("key", style="bold")
        table.add_column("value")
        obs = info.obs
        table.add_row("verdict", "[green]accepted[/] (contract 1)")
        table.add_row("role / algo", f"{info.role} / {info.algo}")
        table.add_row("output", f"{info.output} [{info.n_actions}]")
        table.add_row("observation", f"{obs.channels}×{obs.height}×{obs.width} from a "
                      f"{obs.screen[0]}x{obs.screen[1]} screen, crop {obs.crop}, "
                      f"stack start {obs.stack_start}, {obs.frames} frames")
        table.add_row("frame skip", str(info.frame_skip))
        table.add_row("sha256", info.sha256)
        for key, value in sorted(info.metadata.items()):
            table.add_row(key, value if len(value) <= 200 else value[:200] + "…")
        out.print(table)
    if failed:
        raise typer.Exit(1)


def _config_fields() -> str:
    # training.config is plain dataclasses (no torch), so --help can list the fields even
    # where the training extra is not installed.
    try:
        help_text = importlib.import_module("training.config").config_help()
    except ImportError:
        return ""
    return "Config fields (--set KEY=VALUE):\n\n" + "\n\n".join(
        f"  {line}" for line in help_text.splitlines())


@app.command(epilog=_config_fields())
def train(
    algo: Annotated[str, typer.Argument(
        help="Algorithm: mappo, ppo, a2c, maa2c, dqn, sac or maddpg.", show_default=False)],
    steps: Annotated[int | None, typer.Option(help="Environment steps (default: the "
                                              "preset's).", show_default=False)] = None,
    seed: Annotated[int | None, typer.Option(help="Training seed (default: the preset's).",
                                             show_default=False)] = None,
    preset: Annotated[str, typer.Option(help="Config preset: fast (tuned for 2 CPU cores) "
                                        "or paper (the paper's Table 2).")] = "fast",
    out: Annotated[Path, typer.Option(help="Where the exported policies go.")] = Path(
        "policies"),
    run_dir: Annotated[Path | None, typer.Option(
        help="Checkpoint and training log folder; an interrupted run resumes from it. "
        "[default: runs/ALGO-PRESET-sSEED]", show_default=False)] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="Override one config field, KEY=VALUE (repeatable); the fields are "
        "listed below.", show_default=False)] = None,
) -> None:
    """Train ALGO on Basic and export it to ONNX with a card and a training curve (needs the
    training extra). An interrupted run (Ctrl-C) saves a checkpoint; the same command
    resumes it."""
    try:
        cli = importlib.import_module("training.cli")
    except ImportError as e:
        _fail(f"training needs the training extra: pip install -e '.[training]' ({e})")
    columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn(), TextColumn("{task.fields[rate]} · {task.fields[last]}"))
    with Progress(*columns, console=err, transient=True) as progress:
        task = progress.add_task(f"train {algo}", total=None, rate="", last="no eval yet")

        def update(row):
            fields = {"rate": f"{row['env_steps'] / max(row['wall_s'], 1e-9):.0f} steps/s"}
            if row.get("eval_mean") is not None and row["eval_mean"] == row["eval_mean"]:
                fields["last"] = (f"eval {row['eval_mean']:.1f} "
                                  f"(kills {100 * row['eval_kill_rate']:.0f}%)")
            progress.update(task, completed=row["env_steps"], **fields)

        try:
            result = cli.run_training(algo, steps=steps, seed=seed, preset=preset, out=out,
                                      run_dir=run_dir, overrides=set_ or [],
                                      progress=update,
                                      command=" ".join(["arena", *sys.argv[1:]]))
        except ValueError as e:
            _fail(str(e))
    log = result["log"]
    evals = log.dropna(subset=["eval_mean"]) if "eval_mean" in log else log.iloc[0:0]
    if len(evals):
        last = evals.iloc[-1]
        err.print(f"final eval: {last['eval_mean']:.1f} mean reward over "
                  f"{result['config'].eval_games} games, kills {100 * last['eval_kill_rate']:.0f}%")
    err.print(f"trained in {result['seconds']:.0f} s; run folder {result['run_dir']}; "
              f"policies: {', '.join(str(p) for p in result['policies'])}")


def main() -> None:
    """Entry point: user errors end in one line on stderr, never a traceback."""
    from arena.entrants import EntrantError, Forfeit
    from arena.policy import ContractError
    from arena.scenarios import UnknownScenario
    from arena.tournament import InputError

    try:
        rc = app(standalone_mode=False)
    except (UserError, ContractError, EntrantError, InputError, UnknownScenario, Forfeit) as e:
        err.print(f"arena: error: {e}", markup=False)
        sys.exit(1)
    except (KeyboardInterrupt, typer.Abort):
        _interrupted()
    except TyperException as e:  # usage errors: a bad option, a missing argument
        message = e.format_message() if hasattr(e, "format_message") else str(e)
        if message:  # empty after no_args_is_help has printed the help
            err.print(f"arena: error: {message}", markup=False)
        sys.exit(2)
    if rc == 130:  # Typer turns a KeyboardInterrupt into Exit(130) and returns its code
        _interrupted()
    sys.exit(rc if isinstance(rc, int) else 0)


def _interrupted() -> None:
    # The real stderr, written plainly: the interrupt may have struck while Rich's live
    # progress display had sys.stderr redirected into its buffer.
    sys.__stderr__.write("arena: interrupted; the games finished so far are stored, and the "
                         "same command plays the rest\n")
    sys.__stderr__.flush()
    sys.exit(130)
