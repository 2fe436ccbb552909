"""Applications on top of the library, using its public API only (``pinmm`` and the
``__all__`` of its subpackages; tests/test_architecture.py checks it):

- :mod:`pinmm.apps.report`: ``pinmm reproduce``, the paper's Section VI into a folder;
- :mod:`pinmm.apps.design`: ``pinmm design``, the interactive design page (viser).
"""
