"""``optimize``: the search of the redundancy for the shortest time, and its report."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ..constants import CONTROLLER_RATE_HZ
from ..errors import OptionError
from ..output import check_output_folder, write_atomic, write_json
from .outputs import _checked_problem, _file_options, _outputs, _summary_stream, _wrote
from .text import _fmt_rate, _fmt_vec, _text

OPTIMIZE_OUTPUT_DIR = "redundant_toc_output"


def _search_options(args) -> dict:
    """The command line's --space, --budget and --seed, checked."""
    from ..search.settings import MAX_BUDGET, MAX_SEED

    given = {k: getattr(args, k) for k in ("space", "budget", "seed") if getattr(args, k) is not None}
    if "budget" in given and not 1 <= given["budget"] <= MAX_BUDGET:
        raise OptionError(f"--budget must be in [1, {MAX_BUDGET}]; got {given['budget']}")
    if "seed" in given and not 0 <= given["seed"] <= MAX_SEED:
        raise OptionError(f"--seed must be in [0, {MAX_SEED}]; got {given['seed']}")
    return given


def _optimize_files(problem) -> list[str]:
    stem = Path(problem.source).stem if problem.source is not None else "problem"
    return [f"{stem}_optimized.toml", f"{stem}_evaluations.csv"]


def _cmd_optimize(args) -> int:
    from ..search.executors import make_executor
    from ..search.settings import SearchSettings

    given = _search_options(args)
    if args.trajectory:  # refuse a bad extension before minutes of searching
        from ..io.trajectory_file import check_trajectory_output

        check_trajectory_output(args.trajectory, CONTROLLER_RATE_HZ)

    def check(inputs, problem):
        out = _file_options(args, inputs, [("json", "--json", True),
                                           ("trajectory", "--trajectory", False)])
        if problem is not None:
            names = _optimize_files(problem)
            out["out"] = check_output_folder(args.out, "--out", inputs, names)
            for option in ("json", "trajectory"):
                target = out[option]
                if target is not None and not target.is_stdout and any(
                        Path(target.given).resolve() == (Path(args.out) / n).resolve()
                        for n in names):
                    raise OptionError(
                        f"--{option} {target.given} is a file optimize writes into --out "
                        f"({', '.join(names)}); choose another name")
        return out

    with make_executor(args.workers, args.scheduler, args.connect_timeout, args.task_timeout,
                       dask_logs=args.debug) as executor:  # a Dask address: checked now
        problem, out = _checked_problem(args.problem, check, args.package_dir)
        from ..search.optimize import optimize

        settings = replace(problem.search or SearchSettings(), **given)
        result = optimize(problem, settings, executor)
    verified, failure = _verified(result)
    _write_search(args, out, problem, result, verified)
    if failure is not None:
        raise failure
    return 0


def _verified(result):
    """The search's winner verified (:func:`~redundant_toc.search.report.verify_winner`), or
    None and the error to end the command with (no feasible candidate, the winner refused on
    its own grid)."""
    from ..errors import RedundantTocError
    from ..search.report import no_winner, verify_winner

    if result.best is None:
        return None, no_winner(result)
    try:
        return verify_winner(result), None
    except RedundantTocError as exc:
        return None, exc


def _write_search(args, out, problem, result, verified) -> None:
    """Print the search's summary and write its files, all or nothing: the evaluations table
    (always), the JSON (unless the winner was refused when verified), and with a verified
    winner its problem file and trajectory."""
    from ..search.report import evaluations_csv, summary

    say = _summary_stream(out["json"])
    folder = Path(out["out"].given)
    toml_name, csv_name = _optimize_files(problem)
    if verified is not None:
        print(format_search(result, verified), file=say)
    rows = 0
    with _outputs(out):
        write_atomic(folder / csv_name, _text_writer(evaluations_csv(result)))
        if out["json"] is not None and (verified is not None or result.best is None):
            write_json(out["json"], summary(result, verified))
        if verified is not None:
            write_atomic(folder / toml_name, _text_writer(_winner_file(result, verified.problem)))
            if out["trajectory"] is not None:
                from ..io.trajectory_file import write_trajectory

                rows = write_trajectory(verified.winner.trajectory, out["trajectory"].given,
                                        CONTROLLER_RATE_HZ)
    if verified is None:
        return
    print(f"  wrote             {_text(str(folder / toml_name))} (the winner: redundant-toc "
          f"solve it to reproduce)", file=say)
    print(f"  wrote             {_text(str(folder / csv_name))} ({len(result.evaluations)} "
          f"evaluations)", file=say)
    if out["json"] is not None and not out["json"].is_stdout:
        print(_wrote(out["json"]), file=say)
    if out["trajectory"] is not None:
        print(_wrote(out["trajectory"], f" ({rows} samples at {CONTROLLER_RATE_HZ:g} Hz)"),
              file=say)


def _text_writer(text: str):
    """A :func:`~redundant_toc.output.write_atomic` callback writing ``text`` as UTF-8."""
    return lambda tmp: tmp.write_text(text, encoding="utf-8")


def _winner_file(result, problem) -> str:
    """The winner's problem file (:func:`~redundant_toc.search.report.winner_toml`), checked to
    load back.

    Raises:
        ProblemFileError: the text does not load back as a problem (a bug: it should).
    """
    from ..io.problem import problem_from_dict, tomllib
    from ..search.report import winner_toml

    text = winner_toml(result, problem)
    problem_from_dict(tomllib.loads(text), result.space.base.source)  # it loads back, or a bug
    return text


def format_search(result, check) -> str:
    """The human summary of a search and its verified winner."""
    from ..search.report import TOPPRA_CHECK_GRID

    space, best = result.space, result.best
    refused = sum(not e.feasible for e in result.evaluations)
    w = check.winner.report
    if check.baseline is not None:
        b = check.baseline.report
        given = f"{b.duration_s:.6f} s ({b.resolution_method} from the given start)"
        gain = f", {100 * (1 - w.duration_s / b.duration_s):.2f} % shorter"
    else:
        given, gain = f"refused ({_text(check.baseline_refusal)})", ""
    which = "the problem as given" if best.given else f"candidate {result.best_index}"
    lines = [
        f"{_text(space.base.name)}: {space.name} search, {space.dim} dimension(s), "
        f"{result.optimizer}, seed {result.settings.seed}",
        f"  evaluated         {len(result.evaluations)} candidates on {result.executor} in "
        f"{result.wall_time_s:.2f} s ({refused} refused"
        + ("" if not refused else ": " + ", ".join(
            f"{n} {name}" for name, n in sorted(result.refusals.items()))) + ")",
        f"  given             {given}",
        *([] if space.base.resolution_method == "pseudoinverse" else [
            "  pseudoinverse     " + (
                f"{check.pseudoinverse.report.duration_s:.6f} s (from the given start)"
                if check.pseudoinverse is not None else
                f"refused ({_text(check.pseudoinverse_refusal)})")]),
        f"  best              {w.duration_s:.6f} s{gain} ({which}; {w.grid_points} grid points, "
        f"{best.duration_s:.6f} s on the search grid of {result.settings.grid_points})",
        f"  initial angles    {_fmt_vec(check.problem.joint_angles)} rad",
        f"  max torque ratio  {w.max_torque_ratio:.6f} (checked at {_fmt_rate(w.check_rate_hz)})",
        f"  check (constant limits +/-T): bobrow {check.constant_ours_s:.6f} s, toppra "
        f"({TOPPRA_CHECK_GRID} points) {check.constant_toppra_s:.6f} s, difference "
        f"{100 * check.toppra_difference:.3f} %",
    ]
    if w.min_clearance_m is not None:
        lines.append(f"  min clearance     {w.min_clearance_m:.4f} m (margin "
                     f"{result.settings.clearance_margin:g} m)")
    if check.simulation is not None:
        sim = check.simulation
        lines.append(f"  simulation        open loop (ABA): max joint error "
                     f"{sim.max_joint_error_rad:.3e} rad, max path deviation "
                     f"{sim.max_path_deviation_m:.3e} m")
    return "\n".join(lines)
