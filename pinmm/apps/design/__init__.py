"""The live design page: sliders for every parameter, the linear model's modes, responses
and wheel-load margins redrawn on every change, and the vehicle crossing the road in 3D.

- :mod:`pinmm.apps.design.panels`: :func:`panels`, everything the page shows as plain arrays and
  numbers (no viser: tested on its own);
- :mod:`pinmm.apps.design.page`: the viser server (``pinmm design``), a thin view over
  :func:`panels`; it needs the optional extra ``pip install pinmm[design]`` and is imported
  on its own (``from pinmm.apps.design.page import DesignServer``).
"""

from .panels import DesignPanels, panels

__all__ = ["panels", "DesignPanels"]
