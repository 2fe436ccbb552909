"""``pinmm reproduce``: the paper's Section VI into a folder (:func:`pinmm.apps.report.reproduce`).

    pinmm reproduce --out DIR [--speeds N] [--no-html] [--set NAME=VALUE] [--quiet]
"""

from __future__ import annotations

from ..apps.report import markdown_table, reproduce
from .options import add_param_options, params_from_args

__all__ = ["add_reproduce_arguments", "cli_reproduce"]


def add_reproduce_arguments(parser) -> None:
    """Options of ``pinmm reproduce``: --out DIR, --speeds N, --no-html, --set NAME=VALUE,
    --quiet.

    Args:
        parser: the argparse (sub)parser the options are added to.
    """
    parser.add_argument("--out", default="reproduce", help="output folder (default: reproduce)")
    parser.add_argument("--speeds", type=int, default=20,
                        help="number of sweep speeds from 0.05 to 1 m/s (default 20)")
    parser.add_argument("--no-html", dest="html", action="store_false",
                        help="do not export the HTML animations (and remove example1.html, "
                        "example2.html of an earlier run from the folder)")
    add_param_options(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress output")


def cli_reproduce(args) -> int:
    """Run :func:`pinmm.apps.report.reproduce` from parsed arguments; print the claims table;
    return 0, or 3 if an example run stopped early.

    Args:
        args: the parsed arguments (argparse.Namespace) of ``pinmm reproduce``.
    """
    params = params_from_args(args)
    res = reproduce(args.out, params=params, speeds=int(args.speeds),
                    html=getattr(args, "html", True), progress=not args.quiet)
    print(markdown_table([(c.id, c.paper, c.ours, c.verdict) for c in res.claims],
                         ("id", "paper", "pinmm", "agrees?")))
    print(f"wrote {len(res.files)} files into {res.out_dir} in {res.wall_time:.1f} s; "
          f"report: {res.report}")
    unfinished = [k for k, r in res.results.items() if not r.finished]
    return 3 if unfinished else 0
