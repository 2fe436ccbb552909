"""The design page's export of its inputs as TOML (the "export parameters" button)."""

from __future__ import annotations

from ... import Params, StraightLine

__all__ = ["params_toml"]


def params_toml(params: Params, task: StraightLine, *, elbow: int, interaction: bool,
                contact: str, road: str) -> str:
    """The page's current inputs as TOML: ``[params]`` (every field of ``params``, SI units,
    with its unit in a comment), ``[task]`` (alpha [-], beta [m] of ``task``) and
    ``[options]`` (``elbow`` +1 / -1, ``interaction``, ``contact``, ``road`` as shown on the
    page)."""
    lines = ["# pinmm design: current parameters (SI units)", "[params]"]
    units = Params.units()
    for name, value in params.to_dict().items():
        lines.append(f"{name} = {value!r}  # [{units[name]}]")
    lines += ["", "[task]", f"alpha = {float(task.alpha)!r}  # [-]",
              f"beta = {float(task.beta)!r}  # [m]", "", "[options]",
              f"elbow = {int(elbow)}", f"interaction = {'true' if interaction else 'false'}",
              f'contact = "{contact}"', f'road = "{road}"', ""]
    return "\n".join(lines)
