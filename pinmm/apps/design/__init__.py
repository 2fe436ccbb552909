"""The live design page: sliders for every parameter, the linear model's modes, responses
and wheel-load margins redrawn on every change, and the vehicle crossing the road in 3D.

One module per concept:

- :mod:`~pinmm.apps.design.panels`: :func:`panels`, everything the page shows as plain arrays
  and numbers (no viser: tested on its own);
- :mod:`~pinmm.apps.design.run`: the time-domain run behind the 3D view and its scene track
  (:class:`pinmm.viz.SceneTrack`, the scene the meshcat viewer draws too), streamed from the
  page's worker process (:mod:`~pinmm.apps.design.worker`);
- :mod:`~pinmm.apps.design.inputs`: a page's inputs and the panels and runs computed for them
  (kept for the next page; the server computes the first page's before it is asked);
- :mod:`~pinmm.apps.design.visuals`: the URDF's visual geometry as viser nodes;
- :mod:`~pinmm.apps.design.scene`: the 3D view, posed sample by sample from the track;
- :mod:`~pinmm.apps.design.export`: the page's inputs as TOML;
- :mod:`~pinmm.apps.design.banners`: the error line, the banners and the modes table (HTML);
- :mod:`~pinmm.apps.design.session`: one page's controls, panels and view (a GUI session);
- :mod:`~pinmm.apps.design.server`: the viser server behind the Host/Origin guard
  (:class:`pinmm.viz.HostGuard`), ``pinmm design``. It needs the optional extra
  ``pip install pinmm[design]`` and is imported on its own
  (``from pinmm.apps.design.server import DesignServer``).
"""

from .panels import DesignPanels, panels

__all__ = ["panels", "DesignPanels"]
