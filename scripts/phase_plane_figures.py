"""Phase-plane figures of the multiple-switching examples (curves, MVC, switch points).

    python scripts/phase_plane_figures.py [--examples multi_arc multi_line multi_circle] [--out docs/figures]

Writes ``<example>_phase_plane.png`` and ``.svg`` into ``--out``; docs/results/reference.md shows
the multi_circle PNG.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import solve
from redundant_toc.viz.plots import _pyplot, phase_plane_figure, save_figure

EXAMPLES = ["multi_arc", "multi_line", "multi_circle"]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=EXAMPLES)
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs" / "figures"))
    args = parser.parse_args(argv)
    plt = _pyplot()
    for name in args.examples:
        solution = solve(load_problem(name))
        fig = phase_plane_figure(plt, solution)
        try:
            for path in save_figure(fig, Path(args.out), f"{name}_phase_plane"):
                print(path)
        finally:
            plt.close(fig)
        kinds = ", ".join(sw.kind.value for sw in solution.result.profile.switches)
        print(f"  {solution.report.name}: t_f = {solution.report.duration_s:.6f} s, switches: {kinds}")


if __name__ == "__main__":
    main()
