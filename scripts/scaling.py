"""How solve time grows with the grid and with the number of joints: ours against toppra.

    python scripts/scaling.py [--grids 100 300 ... 100000] [--dofs 3 4 5 6 7] [--out docs/figures]

Left: example 1 (constant limits), solve time (same footing as scripts/compare_toppra.py) against
grid points, log-log, with the three-RNEA floor; a slope of 1 is linear cost. Right: planar
chains of 3 to 7 equal links (generated URDFs, 1.2 m of reach, the tip on a 0.3 m line,
pseudoinverse resolution), time at --dof-grid points against the number of joints. Medians of
--repeats runs (one run for grids above 20000). Writes scaling.png and prints the table.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from redundant_toc.compare import (
    constant_parts,
    floor_time,
    run_bobrow,
    run_toppra,
    toppra_path,
)
from redundant_toc.constraints.torque import ConstantTorqueLimits
from redundant_toc.io.problem import load_problem
from redundant_toc.model.robot import RobotModel
from redundant_toc.paths.task import LinePath
from redundant_toc.pipeline import Parts, build
from redundant_toc.redundancy.pseudoinverse import resolve_pseudoinverse


def chain_urdf(n: int) -> str:
    """A planar chain of n equal thin rods, 1.2 m in all, joint axes along z."""
    length, mass = 1.2 / n, 60.0 / n
    izz = mass * length**2 / 12.0
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}">', '  <link name="base"/>']
    parent = "base"
    for i in range(1, n + 1):
        origin = "0 0 0" if i == 1 else f"{length} 0 0"
        parts += [
            f'  <joint name="joint{i}" type="revolute"><parent link="{parent}"/>'
            f'<child link="link{i}"/><origin xyz="{origin}"/><axis xyz="0 0 1"/>'
            f'<limit lower="-3.1" upper="3.1" effort="{100.0 / i:.3f}" velocity="10"/></joint>',
            f'  <link name="link{i}"><inertial><origin xyz="{length / 2} 0 0"/>'
            f'<mass value="{mass}"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="{izz}" iyz="0" '
            f'izz="{izz}"/></inertial></link>',
        ]
        parent = f"link{i}"
    parts += [f'  <joint name="tip_joint" type="fixed"><parent link="{parent}"/>'
              f'<child link="tip"/><origin xyz="{length} 0 0"/></joint>', '  <link name="tip"/>',
              "</robot>"]
    return "\n".join(parts)


def chain_parts(n: int, folder: Path, base: Parts) -> Parts:
    urdf = folder / f"chain{n}.urdf"
    urdf.write_text(chain_urdf(n))
    robot = RobotModel(urdf, "tip", (0, 1))
    q0 = np.full(n, 0.9 / n)
    q0[0] = 0.1
    line = LinePath(robot.fk(q0), [0.0, -1.0], 0.3)
    path = resolve_pseudoinverse(robot, line, q0)
    limits = ConstantTorqueLimits(robot.joints.effort_nm)
    return Parts(base.problem, robot, line, (limits,), path, None, 0.0)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", type=int, nargs="+",
                        default=[100, 300, 1000, 3000, 10000, 30000, 100000])
    parser.add_argument("--dofs", type=int, nargs="+", default=[3, 4, 5, 6, 7])
    parser.add_argument("--dof-grid", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", default="docs/figures")
    args = parser.parse_args(argv)

    parts = constant_parts(build(load_problem("example1")))
    tp_path = toppra_path(parts)[0]
    grid_rows = []
    print("| grid | floor (ms) | ours (ms) | toppra (ms) |\n|---:|---:|---:|---:|")
    for n in args.grids:
        reps = args.repeats if n <= 20000 else 1
        row = (n, floor_time(parts, n, reps), run_bobrow(parts, n, reps).solve_time_s,
               run_toppra(parts, n, reps, tp_path).solve_time_s)
        grid_rows.append(row)
        print(f"| {n} | {row[1] * 1e3:.2f} | {row[2] * 1e3:.2f} | {row[3] * 1e3:.2f} |")

    dof_rows = []
    print("\n| joints | floor (ms) | ours (ms) | toppra (ms) | duration ours / toppra (s) |\n"
          "|---:|---:|---:|---:|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.dofs:
            chain = chain_parts(n, Path(tmp), parts)
            ours = run_bobrow(chain, args.dof_grid, args.repeats)
            theirs = run_toppra(chain, args.dof_grid, args.repeats, toppra_path(chain)[0])
            row = (n, floor_time(chain, args.dof_grid, args.repeats), ours.solve_time_s,
                   theirs.solve_time_s)
            dof_rows.append(row)
            print(f"| {n} | {row[1] * 1e3:.2f} | {row[2] * 1e3:.2f} | {row[3] * 1e3:.2f} | "
                  f"{ours.duration_s:.5f} / {theirs.duration_s:.5f} |")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    g = np.array(grid_rows)
    ax1.loglog(g[:, 0], g[:, 2] * 1e3, "o-", label="ours (Bobrow, compiled)")
    ax1.loglog(g[:, 0], g[:, 3] * 1e3, "s-", label="toppra (at its best)")
    ax1.loglog(g[:, 0], g[:, 1] * 1e3, "k--", label="floor: 3 RNEA a point")
    ax1.loglog(g[:, 0], g[0, 2] * 1e3 * g[:, 0] / g[0, 0], ":", color="grey",
               label="linear from ours at the first grid")
    ax1.set_xlabel("grid points")
    ax1.set_ylabel("solve time (ms)")
    ax1.set_title("example 1, constant torque limits")
    ax1.legend(fontsize=8)
    d = np.array(dof_rows)
    ax2.plot(d[:, 0], d[:, 2] * 1e3, "o-", label="ours")
    ax2.plot(d[:, 0], d[:, 3] * 1e3, "s-", label="toppra")
    ax2.plot(d[:, 0], d[:, 1] * 1e3, "k--", label="floor")
    ax2.set_xlabel("joints (planar chain, 0.3 m line)")
    ax2.set_ylabel(f"solve time at {args.dof_grid} points (ms)")
    ax2.set_title("degrees of freedom")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "scaling.png", dpi=110)
    print(f"\nwrote {out / 'scaling.png'}")


if __name__ == "__main__":
    main()
