"""Command line: commands only. Settings come from the validated recipe.

Exit codes: 0 success, 2 invalid input, 1 run failure.

Each command imports what it runs inside its own body: `insertctl --help` and `validate`
then load neither pybullet, torch nor the stages.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer

from insertctl import KERNEL_MODES

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Run contact-rich insertion experiments from YAML recipes.",
)

RecipeArg = Annotated[Path, typer.Argument(help="Recipe YAML file.", show_default=False)]
SetOpt = Annotated[
    list[str], typer.Option("--set", help="Override a recipe value: dotted.key=value (repeatable).")
]
OutOpt = Annotated[Path, typer.Option("--out", help="Results folder.")]
WorkersOpt = Annotated[
    int, typer.Option("--workers", min=1, help="Worker processes (default: number of cores).")
]
ResumeOpt = Annotated[
    bool, typer.Option("--resume", help="Finish an interrupted stage, keeping finished episodes.")
]
QuietOpt = Annotated[bool, typer.Option("--quiet", help="No progress bars.")]
BackendOpt = Annotated[
    str,
    typer.Option(
        "--backend", help="Where episodes run: local (worker processes) or ray (a Ray cluster)."
    ),
]
AddressOpt = Annotated[
    str,
    typer.Option(
        "--address",
        help="Ray cluster to join (host:port, or auto for this machine's cluster); default: start a local Ray instance.",
        show_default=False,
    ),
]
RetriesOpt = Annotated[
    int,
    typer.Option(
        "--retries",
        min=0,
        help="Re-run an episode whose worker crashed or was killed, up to N times, in a fresh worker.",
    ),
]
DebugOpt = Annotated[bool, typer.Option("--debug", help="Print the traceback of a failure.")]

_STATE = {"debug": False}


def _fail(exc: Exception) -> None:
    from insertctl.errors import InvalidInput

    if isinstance(exc, InvalidInput):
        for line in exc.problems:
            typer.echo(line, err=True)
        raise typer.Exit(2)
    if _STATE["debug"]:
        detail = getattr(exc, "detail", None)
        if detail:
            typer.echo(detail.rstrip(), err=True)
        _print_traceback(exc)
    typer.echo(f"error: {exc}", err=True)
    raise typer.Exit(1)


def _print_traceback(exc: BaseException) -> None:
    import traceback

    typer.echo("".join(traceback.format_exception(exc)).rstrip(), err=True)


def _where(exc: BaseException) -> str:
    """The innermost frame of insertctl's own code in a traceback, as file:line (function)."""
    import traceback

    package = Path(__file__).resolve().parent
    frames = [
        (f, Path(f.filename).resolve())
        for f in traceback.extract_tb(exc.__traceback__)
        if Path(f.filename).resolve().is_relative_to(package)
    ]
    if not frames:
        return "insertctl"
    f, path = frames[-1]
    return f"{path.relative_to(package.parent)}:{f.lineno} ({f.name})"


def _unexpected(exc: BaseException, what: str) -> None:
    """One line for an error insertctl did not foresee; the traceback with --debug."""
    if _STATE["debug"]:
        _print_traceback(exc)
    message = str(exc).splitlines()[0] if str(exc) else ""
    typer.echo(
        f"error: {what} failed with an unexpected {type(exc).__name__} at {_where(exc)}"
        + (f": {message}" if message else "")
        + ("" if _STATE["debug"] else "; run again with --debug for the traceback"),
        err=True,
    )
    raise typer.Exit(1)


def _load_variants(recipe: Path, overrides: list[str] | None, base):
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_variants

    try:
        return load_variants(recipe, overrides or [], base)
    except InvalidInput as exc:
        _fail(exc)


def _load(recipe: Path, overrides: list[str] | None):
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_recipe

    try:
        return load_recipe(recipe, overrides or [])
    except InvalidInput as exc:
        _fail(exc)


def _backend_problems(backend: str, address: str | None) -> list[str]:
    from insertctl.runner.backends import BACKENDS

    if backend not in BACKENDS:
        return [f"--backend: {backend!r} is not one of {', '.join(BACKENDS)}"]
    if backend == "ray":
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            return [
                "--backend ray: Ray is not installed; install the extra: pip install 'insertctl[ray]'"
            ]
    elif address is not None:
        return ["--address: only with --backend ray"]
    return []


def _os_failure(exc: OSError):
    import errno

    from insertctl.atomic import WriteFailed
    from insertctl.errors import RunFailure

    where = f"{exc.filename}: " if exc.filename else ""
    writing = isinstance(exc, WriteFailed) or exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EROFS)
    what = "cannot write" if writing else "cannot read or access"
    return RunFailure(
        f"{where}{what} ({exc.strerror or exc}); finished work is kept, use --resume once this is fixed"
    )


@contextlib.contextmanager
def _reported(what: str):
    """Every failure of a command as its exit code: invalid input 2, a failed run 1, an OS
    error 1 naming the path, anything else one line (the traceback with --debug)."""
    from insertctl.errors import InvalidInput, RunFailure

    try:
        yield
    except typer.Exit:
        raise
    except (InvalidInput, RunFailure) as exc:
        _fail(exc)
    except OSError as exc:
        _fail(_os_failure(exc))
    except Exception as exc:
        _unexpected(exc, what)


@dataclass(frozen=True)
class RunOptions:
    out: Path
    workers: int | None
    resume: bool
    quiet: bool
    backend: str
    address: str | None
    retries: int


def _stages(
    command: str, recipe: Path, overrides, opts: RunOptions, stages: tuple[str, ...]
) -> None:
    from insertctl.errors import InvalidInput

    base = _load(recipe, overrides)  # with its variants, for the joined report
    variants = _load_variants(recipe, overrides, base)
    loaded = variants[0][1]
    problems = _backend_problems(opts.backend, opts.address)
    if opts.out.exists() and not opts.out.is_dir():
        problems.append(f"--out: {opts.out} is not a folder")
    if problems:
        _fail(InvalidInput(problems))
    from insertctl.report.paper import table_name
    from insertctl.rundir import RunLock
    from insertctl.runner.backend import local_cpus
    from insertctl.runner.backends import make_backend
    from insertctl.stages import Context, join_variants, run_stage

    backend = None
    try:
        with (
            _reported(f"insertctl {command.split()[1]}"),
            RunLock(opts.out, loaded.recipe.name, command),
        ):
            # default: the cores this process may run on (a container's limit); Ray: the cluster's
            workers = opts.workers or (0 if opts.backend == "ray" else local_cpus())
            backend = make_backend(opts.backend, workers, opts.retries, opts.address)
            done: list = []
            for variant, loaded_v in variants:
                if variant and not opts.quiet:
                    typer.echo(f"variant {variant}", err=True)
                ctx = Context(loaded_v, opts.out, workers, opts.resume, opts.quiet, command,
                              backend, variant=variant, siblings=tuple(done))  # fmt: skip
                for stage in stages:
                    result = run_stage(ctx, stage)
                    if stage == "report" and variant is None:
                        _print_table(
                            result,
                            loaded.recipe.name,
                            ctx.run.tables / f"{table_name(loaded.recipe)}.md",
                        )
                done.append(ctx)
            if variants[0][0] is not None and "report" in stages:
                table, path = join_variants(base, done, opts.out, command)
                _print_table(table, loaded.recipe.name, path)
    finally:
        if backend is not None:
            try:
                backend.close()
            except Exception:  # never hide the error that ended the run
                pass


def _print_table(table, name: str, path: Path) -> None:
    from rich.console import Console
    from rich.table import Table

    from insertctl.report.tables import fmt

    t = Table(title=name if path.stem == name else f"{name}: {path.stem}", caption=str(path))
    for col in table.columns:
        t.add_column(
            str(col),
            justify="left" if col in ("controller", "object") else "right",
            overflow="fold",
        )
    for _, row in table.iterrows():
        t.add_row(*[fmt(v) for v in row])
    Console(width=max(160, Console().width)).print(t)


@app.command()
def validate(
    recipes: Annotated[list[Path], typer.Argument(help="Recipe YAML files.")],
    set_: SetOpt = None,
    debug: DebugOpt = False,
) -> None:
    """Check recipes; print one `dotted.path: message` line per problem (exit 2)."""
    _STATE["debug"] = debug
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_recipe

    problems = []
    for path in recipes:
        try:
            load_recipe(path, set_ or [])
        except InvalidInput as exc:
            # name the file on lines that do not already start with it
            problems += [
                p if len(recipes) == 1 or p.startswith(str(path)) else f"{path}: {p}"
                for p in exc.problems
            ]
        else:
            typer.echo(f"{path}: ok")
    if problems:
        _fail(InvalidInput(problems))


def _stage_command(name: str, stages: tuple[str, ...], doc: str):
    def command(
        recipe: RecipeArg,
        set_: SetOpt = None,
        out: OutOpt = Path("results"),
        workers: WorkersOpt = None,
        resume: ResumeOpt = False,
        quiet: QuietOpt = False,
        backend: BackendOpt = "local",
        address: AddressOpt = None,
        retries: RetriesOpt = 0,
        debug: DebugOpt = False,
    ) -> None:
        _STATE["debug"] = debug
        words = [
            "insertctl",
            name,
            str(recipe),
            *(f"--set {s}" for s in set_ or []),
            f"--out {out}",
        ]
        words += [f"--workers {workers}"] if workers else []
        words += ["--resume"] if resume else []
        words += [f"--backend {backend}"] if backend != "local" else []
        words += [f"--address {address}"] if address else []
        words += [f"--retries {retries}"] if retries else []
        opts = RunOptions(out, workers, resume, quiet, backend, address, retries)
        _stages(" ".join(words), recipe, set_, opts, stages)

    command.__doc__ = doc
    return command


app.command("collect")(
    _stage_command("collect", ("collect",), "Record glance episodes for training data.")
)
app.command("train")(
    _stage_command("train", ("train",), "Fit the recipe's models on the collected data.")
)
app.command("eval")(
    _stage_command("eval", ("eval",), "Run test episodes for the controller and baselines.")
)
app.command("report")(
    _stage_command("report", ("report",), "Write and print the result tables and figures.")
)
app.command("run")(
    _stage_command(
        "run",
        ("collect", "train", "eval", "report"),
        "Run every stage: collect, train, eval, report.",
    )
)


@app.command()
def objects(
    objects_dir: Annotated[
        Path, typer.Option("--objects-dir", help="Extra folder of object YAML files.")
    ] = None,
    probe: Annotated[
        bool,
        typer.Option(
            "--probe", help="Also measure the clearance felt in simulation (a few seconds)."
        ),
    ] = False,
    markdown: Annotated[bool, typer.Option("--markdown", help="Print a Markdown table.")] = False,
    debug: DebugOpt = False,
) -> None:
    """List the objects with their dimensions and clearances."""
    _STATE["debug"] = debug
    from insertctl.errors import InvalidInput
    from insertctl.objects.library import PACKAGE_OBJECTS, load_library
    from insertctl.scene.listing import COLUMNS, object_rows, to_markdown

    try:
        if objects_dir is not None and not objects_dir.is_dir():
            raise InvalidInput([f"--objects-dir: {objects_dir} is not a folder"])
        lib = load_library(PACKAGE_OBJECTS)
        if objects_dir is not None:
            lib.update(load_library(objects_dir))
    except InvalidInput as exc:
        _fail(exc)
    rows = object_rows(lib, probe)
    columns = COLUMNS + (["felt mm"] if probe else [])
    if markdown:
        typer.echo(to_markdown(columns, rows), nl=False)
        return
    from rich.console import Console
    from rich.table import Table

    t = Table(title="objects")
    for col in columns:
        t.add_column(col)
    for row in rows:
        t.add_row(*row)
    Console(width=200).print(t)


@app.command()
def fields(
    prefix: Annotated[
        str, typer.Argument(help="Only settings whose path starts with this, e.g. glance.")
    ] = "",
) -> None:
    """List every recipe setting: dotted path, type, default, description."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from insertctl.recipe.fields import all_fields

    t = Table(title="recipe settings (params[NAME]: parameters of the part named NAME)")
    for col in ("setting", "type", "default", "description"):
        t.add_column(col, overflow="fold")
    for row in all_fields():
        if row[0].startswith(prefix):
            t.add_row(*map(escape, row))
    Console(width=max(160, Console().width)).print(t)


@app.command()
def compare(
    run_a: Annotated[
        Path, typer.Argument(help="A run folder (<out>/<recipe>).", show_default=False)
    ],
    run_b: Annotated[
        Path, typer.Argument(help="Another run of the same recipe.", show_default=False)
    ],
) -> None:
    """Compare two runs of one recipe table by table: the same bytes, or every differing cell
    within its 95 % interval (exit 0); else the cells that disagree (exit 1)."""
    from insertctl.errors import InvalidInput
    from insertctl.report.compare import compare_runs, kernel_differences, summary_lines

    try:
        results = compare_runs(run_a, run_b)
    except InvalidInput as exc:
        _fail(exc)
    for line in summary_lines(results) + kernel_differences(run_a, run_b):
        typer.echo(line)
    bad = [r for r in results if r.status in ("disagrees", "missing")]
    typer.echo(
        f"{len(results) - len(bad)} of {len(results)} tables agree"
        + ("" if not bad else f"; {len(bad)} do not")
    )
    raise typer.Exit(1 if bad else 0)


@app.command()
def fidelity(out: OutOpt = Path("results")) -> None:
    """Score every paper table in OUT against its paper (claims held, settled, contradicted;
    distance to the paper's values): OUT/fidelity.csv and OUT/fidelity.md."""
    from insertctl.errors import InvalidInput
    from insertctl.report.fidelity import markdown, write

    if not out.is_dir():
        _fail(InvalidInput([f"--out: {out} is not a folder"]))
    board = write(out, out)
    typer.echo(markdown(board))


@app.command()
def show(
    recipe: RecipeArg,
    set_: SetOpt = None,
    object_name: Annotated[
        str, typer.Option("--object", help="Object to show (default: the recipe's first).")
    ] = None,
    record: Annotated[
        Path, typer.Option("--record", help="Render the episode to this GIF (CPU renderer).")
    ] = None,
    controller: Annotated[
        str,
        typer.Option(
            "--controller",
            help="The recipe's controller or one of its baselines (default: the controller).",
        ),
    ] = None,
    trial: Annotated[
        int,
        typer.Option(
            "--trial", min=0, help="Which eval trial of the object (same seeds as the eval stage)."
        ),
    ] = 0,
    gui: Annotated[
        bool, typer.Option("--gui", help="Open the pybullet window (needs a display).")
    ] = False,
    variant: Annotated[
        str,
        typer.Option(
            "--variant", help="The recipe's variant (default: its first, where it has some)."
        ),
    ] = None,
    out: OutOpt = Path("results"),
    debug: DebugOpt = False,
) -> None:
    """Replay one eval episode (object, controller, trial) and describe it step by step."""
    _STATE["debug"] = debug
    from insertctl import parts
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_variant

    base = _load(recipe, set_)
    names_v = list(base.recipe.variants)
    if variant is not None and variant not in names_v:
        _fail(InvalidInput([f"--variant: {variant!r} is not among the recipe's variants ({', '.join(names_v) or 'none'})"]))  # fmt: skip
    variant = variant or (names_v[0] if names_v else None)
    try:
        loaded = load_variant(recipe, variant, set_ or []) if variant else base
    except InvalidInput as exc:
        _fail(exc)
    problems = []
    if gui and not os.environ.get("DISPLAY"):
        problems.append(
            "--gui: needs a display (DISPLAY is not set); use --record FILE.gif instead"
        )
    if record is not None and (record.is_dir() or record.suffix.lower() != ".gif"):
        problems.append(f"--record: {record} must be a .gif file path")
    if object_name is not None and object_name not in loaded.objects:
        problems.append(
            f"--object: {object_name!r} is not in scene.objects ({', '.join(loaded.objects)})"
        )
    names = [c.key for c in loaded.recipe.controllers()]
    if not parts.EPISODE_KINDS.get(loaded.recipe.kind.name).load().replayable:
        problems.append(
            f"kind.name: show replays the eval trials of the glance_loop, collaborative, tactile_pose and tactile_insertion kinds; this recipe's episodes are {loaded.recipe.kind.name!r} (its eval trials are in data/eval/)"
        )
    if gui and loaded.recipe.kind.name != "glance_loop":
        problems.append(
            "--gui: the pybullet window shows glance-loop episodes; use --record FILE.gif"
        )
    if trial >= loaded.recipe.eval.episodes_per_object:
        problems.append(
            f"--trial: {trial} is not an eval trial (eval.episodes_per_object is {loaded.recipe.eval.episodes_per_object})"
        )
    if controller is not None and controller not in names:
        problems.append(
            f"--controller: {controller!r} is not among the recipe's controllers ({', '.join(names)})"
        )
    if problems:
        _fail(InvalidInput(problems))
    from insertctl.show import show_collaborative, show_episode, show_tactile, show_tactile_pose

    with _reported("insertctl show"):
        ci = names.index(controller) if controller else 0
        name = object_name or next(iter(loaded.recipe.eval_objects()))
        if loaded.recipe.kind.name == "collaborative":
            show_collaborative(loaded, name, ci, trial, record, out, variant)
        elif loaded.recipe.kind.name == "tactile_insertion":
            show_tactile(loaded, name, ci, trial, record, out, variant)
        elif loaded.recipe.kind.name == "tactile_pose":
            show_tactile_pose(loaded, name, ci, trial, record, out, variant)
        else:
            show_episode(loaded, name, ci, trial, record, gui, out, variant)


def main() -> None:
    import signal

    def terminate(signum, frame):  # SIGTERM stops like Ctrl-C: the worker pool shuts down
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminate)
    mode = os.environ.get("INSERTCTL_KERNELS", "native")
    if mode not in KERNEL_MODES:
        typer.echo(f"INSERTCTL_KERNELS: unknown mode {mode!r} (one of: {', '.join(KERNEL_MODES)})", err=True)  # fmt: skip
        sys.exit(2)
    try:
        app(standalone_mode=True)
    except SystemExit as exc:
        if exc.code == 130:  # typer's exit for KeyboardInterrupt
            typer.echo("interrupted; finished episodes are kept (use --resume)", err=True)
            sys.exit(1)
        raise
    except Exception as exc:  # outside any command's own handling: still one line
        try:
            _unexpected(exc, "insertctl")
        except typer.Exit as done:
            sys.exit(done.exit_code)
