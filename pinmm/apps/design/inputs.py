"""The design page's inputs (:class:`PageInputs`) and what was computed for them.

The linear panels (:func:`pinmm.apps.design.panels`) and the time-domain runs
(:func:`pinmm.apps.design.run.run_stages`) depend on the inputs alone, so a process keeps the
latest of each (least recently used out: :meth:`PageInputs.panels`, :func:`stored_run`)
for every page it serves: a new page starts from the panels and the run of the paper's example, which the server
computes before the first page asks (:func:`warm_up`); a slider moved back, or "reset to
Table I", finds its panels again.
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass

import numpy as np

from ... import Params, StraightLine, example_task
from ...road import ISO8608_CLASSES, HarmonicRoad, ISO8608Road
from ...system import LRU
from .panels import DesignPanels, panels, speed_grid

__all__ = ["ROADS", "PageInputs", "stored_run", "store_run", "computed_run", "forget",
           "warm_up", "MAX_PANELS", "MAX_RUNS"]

#: The road choices.
ROADS = ("harmonic (U0, wavelength)",) + tuple(f"ISO 8608 class {c}" for c in ISO8608_CLASSES)
#: Panels kept (the latest inputs').
MAX_PANELS = 32
#: Time-domain runs kept (their :class:`pinmm.viz.SceneTrack`, about 0.6 MB each).
MAX_RUNS = 8


@dataclass(frozen=True)
class PageInputs:
    """Everything a page's panels and run depend on (hashable: a key of the caches).

    Attributes:
        params: the physical parameters [SI].
        task: the line Y = alpha X + beta in {S} (a :class:`pinmm.StraightLine`).
        elbow: +1 / -1 inverse-kinematics branch.
        interaction: the arm acts on the vehicle (True) or not.
        contact: "unilateral" or "bilateral".
        road_name: one of :data:`ROADS`.
        arm: a real arm from a URDF (:class:`pinmm.Arm`) on the vehicle, or None (the
            paper's arm).
    """

    params: Params
    task: StraightLine
    elbow: int = 1
    interaction: bool = True
    contact: str = "unilateral"
    road_name: str = ROADS[0]
    arm: object = None

    @classmethod
    def example(cls, example: int = 1, arm=None) -> "PageInputs":
        """A new page's inputs: Table I and the paper's ``example`` line (1 or 2).

        Args:
            example: the paper's example line.
            arm: the :class:`pinmm.Arm` on the vehicle, or None.
        """
        return cls(Params(), example_task(example), arm=arm)

    def road(self):
        """The road: the harmonic road U0 sin(2 pi X / wavelength) of ``params`` [m] or an
        ISO 8608 road of the chosen class (seed 0)."""
        if self.road_name.startswith("ISO"):
            return ISO8608Road(self.road_name.rsplit(" ", 1)[1], seed=0)
        return HarmonicRoad(self.params.U0, self.params.wavelength)

    def run_args(self) -> tuple:
        """The arguments of :func:`pinmm.apps.design.run.run_stages` (and ``compute_run``)."""
        return (self.params, self.task, self.elbow, self.interaction, self.contact,
                self.road(), self.arm)

    def panels(self) -> DesignPanels:
        """:func:`pinmm.apps.design.panels` on the page's speed grid (:func:`speed_grid`
        and the current speed), kept for the latest :data:`MAX_PANELS` inputs (the contact
        model does not enter; with a URDF arm, its linear model). Raises as ``panels``
        (nothing is kept then)."""
        iso = self.road_name.startswith("ISO")
        return _panels(self.params, self.task, self.elbow, self.interaction,
                       self.road_name if iso else None, self.arm)


@functools.lru_cache(maxsize=MAX_PANELS)
def _panels(params: Params, task: StraightLine, elbow: int, interaction: bool,
            iso_road: str | None, arm=None) -> DesignPanels:
    grid = np.union1d(speed_grid(params), [params.v])
    road = PageInputs(params, task, road_name=iso_road).road() if iso_road else None
    return panels(params, task, elbow=elbow, interaction=interaction, speeds=grid, road=road,
                  arm=arm)


#: The runs computed in this process (only those: a lookup stores nothing).
_RUNS = LRU(MAX_RUNS)
#: The runs being computed (:func:`computed_run`): inputs -> the lock its computer holds.
_COMPUTING: dict = {}
_COMPUTING_LOCK = threading.Lock()


def stored_run(inputs: PageInputs):
    """The :class:`pinmm.viz.SceneTrack` of the whole run computed for ``inputs`` in this
    process (kept for the latest :data:`MAX_RUNS` inputs whose runs were stored), or None.
    A lookup, found or not, keeps every stored run.

    Args:
        inputs: the page's inputs.
    """
    return _RUNS.get(inputs)


def store_run(inputs: PageInputs, track) -> None:
    """Keep ``track``, the whole run of ``inputs`` (see :func:`stored_run`; the least recently
    used of :data:`MAX_RUNS` stored runs goes).

    Args:
        inputs: the page's inputs.
        track: its :class:`pinmm.viz.SceneTrack`.
    """
    _RUNS.put(inputs, track)


def computed_run(inputs: PageInputs, compute):
    """The run of ``inputs`` computed once in this process: the stored one
    (:func:`stored_run`), or the track ``compute()`` returns, then stored. While one thread
    computes the run of some inputs (the server's warm-up, a page), another that asks for the
    same inputs waits for it and gets its run instead of computing it again; should that
    computation fail, the waiting thread computes the run itself.

    Args:
        inputs: the page's inputs.
        compute: a function of no arguments that computes the run (its
            :class:`pinmm.viz.SceneTrack`); its errors are raised here.

    Returns:
        (track, computed): the run and whether this call computed it.
    """
    while True:
        track = _RUNS.get(inputs)
        if track is not None:
            return track, False
        with _COMPUTING_LOCK:
            busy = _COMPUTING.get(inputs)
            if busy is None:
                busy = _COMPUTING[inputs] = threading.Lock()
                busy.acquire()
                break
        with busy:  # another thread computes this run: wait for it, then look again
            pass
    try:
        track = _RUNS.get(inputs)  # stored by a thread that finished in between
        if track is not None:
            return track, False
        track = compute()
        store_run(inputs, track)
        return track, True
    finally:
        with _COMPUTING_LOCK:
            del _COMPUTING[inputs]
        busy.release()


def forget() -> None:
    """Forget every panels and run kept in this process."""
    _panels.cache_clear()
    _RUNS.clear()


def warm_up(worker=None, examples=(1, 2), arm=None) -> None:
    """Compute what a new page shows first, before it asks: the panels of each of the
    paper's ``examples`` and the run of the first (in ``worker``, a
    :class:`pinmm.apps.design.worker.RunWorker`, when given; kept, and computed once:
    :func:`computed_run`, so that a page asking for it meanwhile waits for this run).

    Args:
        worker: the page's worker process, or None (no run).
        examples: the example lines (1, 2) whose panels are computed.
        arm: the :class:`pinmm.Arm` on the vehicle, or None.
    """
    for example in examples:
        PageInputs.example(example, arm).panels()
    if worker is not None:
        first = PageInputs.example(examples[0], arm)
        computed_run(first, lambda: worker.call("run_stages", *first.run_args()))
