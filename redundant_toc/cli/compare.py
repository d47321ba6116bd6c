"""``compare``: our solver beside toppra on the same joint path."""

from __future__ import annotations

from ..errors import OptionError, SolverError
from ..output import write_json
from .outputs import _checked_problem, _file_options, _grid, _outputs, _summary_stream, _wrote
from .text import _text


def _cmd_compare(args) -> int:
    _grid("--bobrow-grid", args.bobrow_grid)
    _grid("--toppra-grid", args.toppra_grid)
    if not 1 <= args.repeats <= 1000:
        raise OptionError(f"--repeats must be in [1, 1000]; got {args.repeats}")
    problem, out = _checked_problem(args.problem, lambda inputs, _: _file_options(
        args, inputs, [("json", "--json", True)]), args.package_dir)
    from ..compare import compare

    result = compare(problem, args.bobrow_grid, args.toppra_grid, args.repeats)
    b, t = result["bobrow"], result["toppra"]
    say = _summary_stream(out["json"])
    print(f"{_text(result['name'])}: {result['limits']} (same joint path, same RNEA)", file=say)
    print(f"  {'solver':8s} {'grid':>7s} {'duration (s)':>14s} {'median time (ms)':>17s}",
          file=say)
    for label, r in (("bobrow", b), ("toppra", t)):
        duration = "failed" if r["failed"] else f"{r['duration_s']:.8f}"
        print(
            f"  {label:8s} {r['grid_points']:7d} {duration:>14s} "
            f"{r['solve_time_s'] * 1e3:17.2f}", file=say
        )
    failed = result["failed"]
    for label, why in failed.items():   # a failed motion has no duration to compare
        print(f"  {label}: failed \N{EM DASH} {_text(why)}", file=say)
    if not failed:
        print(
            f"  durations differ by {result['duration_rel_diff'] * 100:.4f} %; "
            f"bobrow takes {result['time_ratio']:.3f} of toppra's time ({b['repeats']} repeats)",
            file=say,
        )
    if out["json"] is not None:
        with _outputs(out):
            write_json(out["json"], result)
        if not out["json"].is_stdout:
            print(_wrote(out["json"], label="  wrote "), file=say)
    if failed:  # a comparison in which a solver failed is no result: exit 3, said in one line
        grids = {"bobrow": "--bobrow-grid", "toppra": "--toppra-grid"}
        raise SolverError(
            f"no comparison: {' and '.join(failed)} failed (the table above says why); a "
            f"grid too coarse for the path fails the check, raise "
            f"{' and '.join(grids[label] for label in failed)}")
    return 0
