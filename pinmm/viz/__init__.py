"""Side-on 3D view of a simulated run in meshcat: live viewer, animation and static HTML.

Modules (one concept each):

- :mod:`pinmm.viz.track`: the one backend-neutral scene of a run (:class:`SceneTrack`: URDF
  visuals placed by Pinocchio, wheels on the road, road, springs, target line, end-effector
  path, per-sample poses as arrays), drawn by meshcat here and by viser on the design page;
- :mod:`pinmm.viz.arm_visuals`: the visual geometry both draw (a URDF arm's meshes where they
  load, simple shapes between its joints where they do not, with an
  :class:`ArmVisualWarning` naming the link and the reason);
- :mod:`pinmm.viz.scene`: that track in meshcat, animated (camera framing; the display
  frame {S} -> meshcat);
- :mod:`pinmm.viz.export`: the self-contained offline HTML page (:func:`export_html`,
  :func:`scene_html`) with its legend column;
- :mod:`pinmm.viz.server`: :class:`Viewer`, with meshcat's server in a subprocess pinmm owns
  (:mod:`pinmm.viz.meshcat_server`, run with ``python -m``; loopback only);
- :mod:`pinmm.viz.guard`: the one Host/Origin check of both local servers (meshcat's and the
  design page's) and :class:`HostGuard`, the TCP front that applies it for viser;
- :mod:`pinmm.viz.shapes`: the flat meshes (ribbons, spring zig-zag).

The command-line part (``pinmm view``, ``pinmm animate``) is :mod:`pinmm.cli.view`.
meshcat itself is imported only when something is drawn (start-up cost).

Two ways to look at a run:

- :class:`Viewer` starts meshcat's server (a subprocess pinmm owns, listening on 127.0.0.1 only)
  and plays :meth:`Viewer.animate` in any browser opened at :attr:`Viewer.url`;
- :func:`export_html` writes a single self-contained HTML file (three.js and meshcat's viewer
  embedded, no network) with the animation, its time slider and play controls, and a legend.
  It needs no server.

A run saved with :meth:`pinmm.SimulationResult.to_json` is read back with
:meth:`pinmm.SimulationResult.from_json` (``pinmm view --result FILE``).

Example (not run as a doctest)::

    from pinmm.simulate import simulate
    from pinmm.tasks import example_task
    from pinmm.viz import export_html
    export_html(simulate(example_task(1), t_end=2.0), "run.html")
"""

from __future__ import annotations

from .._lazy import lazy_package
from ..errors import ViewerError

# imported on first use (pinmm._lazy): the meshcat server subprocess imports pinmm.viz.guard
# only
lazy_package(__name__, {
    "export_html": ".export", "scene_html": ".export", "HostGuard": ".guard",
    "refusal": ".guard", "ROBOT_NODE": ".scene", "ROOT_NODE": ".scene", "Viewer": ".server",
    "dashed_ribbon": ".shapes", "ground_fill": ".shapes", "polyline_ribbon": ".shapes",
    "spring_polyline": ".shapes", "COLORS": ".track", "GROUND_OFFSET": ".track",
    "WHEEL_AXLES": ".track", "Z_SPRING": ".track", "SceneTrack": ".track", "Visual": ".track",
    "ArmVisualWarning": ".arm_visuals", "visual_geometry": ".arm_visuals",
})

__all__ = [
    "Viewer", "export_html", "scene_html", "ViewerError",
    "SceneTrack", "Visual", "HostGuard", "refusal", "ArmVisualWarning", "visual_geometry",
    "GROUND_OFFSET", "COLORS", "ROBOT_NODE", "ROOT_NODE", "WHEEL_AXLES", "Z_SPRING",
    "polyline_ribbon", "dashed_ribbon", "ground_fill", "spring_polyline",
]
