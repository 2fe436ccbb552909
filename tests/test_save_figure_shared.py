"""save_figure's one Agg renderer per figure and one mathtext parser per process: the pixels
of figures with mathtext labels and log axes (parsed labels shared from one figure to the
next) are those of matplotlib's own ``savefig``, and the figure gets its canvas back."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from pinmm import plots


def _figure(k: int) -> Figure:
    """A constrained figure with log axes (tick labels in mathtext), mathtext axis labels
    and a legend; ``k`` varies the data and the labels' sizes."""
    fig = Figure(figsize=(5.0, 3.0 + 0.2 * k), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    x = np.linspace(0.05, 1.5, 50)
    ax1.semilogy(x, 10.0 ** (-3 * x - k), label=r"$\theta_1$")
    ax2.loglog(x, x ** (2 + k), "--", label=r"$f_n \lambda$")
    ax1.set_xlabel(r"$v$ [m/s]", fontsize=8 + k)
    ax2.set_ylabel(r"${\psi}$ [deg]")
    for ax in (ax1, ax2):
        ax.legend(loc="best", fontsize=7)
    return fig


def test_figures_in_turn_have_the_pixels_of_savefig(tmp_path):
    for k in range(2):  # the second figure parse their labels from the shared cache
        ref = _figure(k)
        ref.savefig(tmp_path / f"ref{k}.png", dpi=110)
        fig = _figure(k)
        canvas = fig.canvas
        plots.save_figure(fig, tmp_path / f"f{k}.png")
        assert fig.canvas is canvas and fig.get_layout_engine() is not None
        a = np.asarray(Image.open(tmp_path / f"f{k}.png"))
        b = np.asarray(Image.open(tmp_path / f"ref{k}.png"))
        assert a.shape == b.shape and np.array_equal(a, b)


def test_vector_formats_are_left_to_savefig(tmp_path):
    """An SVG goes through matplotlib's own backend choice (no Agg canvas set): the file is
    an SVG document."""
    path = plots.save_figure(_figure(0), tmp_path / "f.svg")
    assert path.read_text()[:200].lstrip().startswith("<?xml")


def _save_in_child(args):
    k, path = args
    plots.save_figure(_figure(k), path)
    return path


def test_forked_workers_draw_the_parents_pixels(tmp_path):
    """The parser this process filled is not used by forked pool workers drawing at once (its
    fonts read through file offsets shared across the fork: broken glyphs, "invalid
    outline"): four figures drawn by two forked workers each have the pixels of matplotlib's
    savefig in this process."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    plots.save_figure(_figure(0), tmp_path / "parent.png")  # the shared parser, in use here
    jobs = [(k % 2, tmp_path / f"child{k}.png") for k in range(8)]
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as pool:
        done = list(pool.map(_save_in_child, jobs))
    for (k, path), out in zip(jobs, done):
        ref = tmp_path / f"ref{k}.png"
        if not ref.exists():
            _figure(k).savefig(ref, dpi=110)
        assert np.array_equal(np.asarray(Image.open(out)), np.asarray(Image.open(ref)))
