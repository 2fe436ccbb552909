"""Output paths, checked before anything is written: the public face of the checks every
writer of pinmm uses (a missing folder is named, pinmm never creates one), for the
applications on top of the library (:mod:`pinmm.apps`)."""

from __future__ import annotations

from ._checks import check_output_path, output_path

__all__ = ["check_output_path", "output_path"]
