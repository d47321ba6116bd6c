"""The figures: every one written by ``plot`` and ``demo``, as PNG of the documented size and SVG;
matplotlib and meshcat stay out of the solver core."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import pytest

from redundant_toc.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

#: figure -> PNG size in pixels (width, height): FIGURE_SIZES_IN times DPI = 100 in plots.py
EXPECTED_PX = {
    "strobe": (800, 700),
    "phase_plane": (800, 800),
    "joints": (800, 700),
    "torques": (800, 800),
    "tracking": (800, 500),
}

#: example 1 always; an obstacle example (example 3) when it is shipped
PLOT_EXAMPLES = ["example1"] + (["example3"] if (EXAMPLES / "example3.toml").exists() else [])


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from the PNG signature and IHDR chunk."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def check_figures(folder: Path, prefix: str, figures=EXPECTED_PX) -> None:
    for name, size in figures.items():
        png = folder / f"{prefix}_{name}.png"
        svg = folder / f"{prefix}_{name}.svg"
        assert png.stat().st_size > 10_000, f"{png} is (nearly) empty"
        assert png_size(png) == size, name
        text = svg.read_text(encoding="utf-8")
        assert "<svg" in text[:2000] and text.rstrip().endswith("</svg>")
    assert not list(folder.glob(".*.tmp")), "an atomic write left a temporary file"


@pytest.mark.parametrize("example", PLOT_EXAMPLES)
def test_plot_command_writes_every_figure(tmp_path, capsys, example):
    out = tmp_path / "figures"
    code = main(["plot", str(EXAMPLES / f"{example}.toml"), "--out", str(out),
                 "--grid-points", "400"])
    assert code == 0, capsys.readouterr().err
    check_figures(out, example)
    assert len(list(out.iterdir())) == 2 * len(EXPECTED_PX)


def test_plot_without_simulation_skips_the_tracking_figure(tmp_path):
    out = tmp_path / "figures"
    out.mkdir()
    stale = out / "example2_strobe.png"
    stale.write_bytes(b"old")  # replaced whole by the atomic write
    assert main(["plot", str(EXAMPLES / "example2.toml"), "--out", str(out), "--grid-points",
                 "300", "--no-simulation"]) == 0
    figures = {k: v for k, v in EXPECTED_PX.items() if k != "tracking"}
    check_figures(out, "example2", figures)
    assert not (out / "example2_tracking.png").exists()


def test_demo_writes_figures_and_replay(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    check_figures(out, "example1")
    html = out / "example1_replay.html"
    assert html.stat().st_size > 500_000  # meshcat's viewer is embedded
    text = capsys.readouterr().out
    assert str(out.resolve()) in text and html.resolve().as_uri() in text


def test_core_imports_neither_matplotlib_nor_meshcat():
    code = (
        "import sys\n"
        "import redundant_toc.pipeline, redundant_toc.simulation, redundant_toc.cli\n"
        "import redundant_toc.viz.plots, redundant_toc.viz.replay\n"
        "bad = [m for m in ('matplotlib', 'meshcat') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_matplotlib_is_one_line_with_a_hint(tmp_path):
    # a real interpreter in which `import matplotlib` fails, as on an install without [plots]
    code = (
        "import sys\n"
        "sys.modules['matplotlib'] = None\n"
        "from redundant_toc.cli import main\n"
        f"sys.exit(main(['plot', {str(EXAMPLES / 'example1.toml')!r}, '--out', "
        f"{str(tmp_path / 'x')!r}, '--grid-points', '200', '--no-simulation']))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1
    assert "pip install" in proc.stderr and "matplotlib" in proc.stderr
    assert "Traceback" not in proc.stderr
