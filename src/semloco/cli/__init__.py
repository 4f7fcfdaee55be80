"""The ``semloco`` command line.

One module per command family; this one assembles them into the ``semloco`` parser:

semloco walk | emulate | precompile                      `semloco.cli.walk`
semloco terrains | render                                `semloco.cli.terrain`
semloco collect | teleop | data | offroad-sim | pretrain | train | speedmap
                                                         `semloco.cli.learning`
semloco bench perf | scenarios | sweep | wedges | looks | env | udp | policy | ablation | perception
             | trail
                                                         `semloco.cli.bench`
semloco demo | reproduce                                 `semloco.cli.jobs`
semloco report redraw                                    `semloco.cli.report`

The argument types they share are in `semloco.cli.args`. Library code never imports this
package (the import-linter layer contract in pyproject.toml puts it on top).
"""

from __future__ import annotations

import argparse
import os
import sys

from semloco.cli import bench, jobs, learning, report, terrain, walk


def build_parser() -> argparse.ArgumentParser:
    """The ``semloco`` parser with every subcommand; each sets ``run``, its handler."""
    parser = argparse.ArgumentParser(prog="semloco", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True)
    walk.add_walk(sub)
    bench.add_bench(sub)
    terrain.add_terrains(sub)
    terrain.add_render(sub)
    walk.add_emulate(sub)
    walk.add_precompile(sub)
    jobs.add_demo(sub)
    jobs.add_reproduce(sub)
    learning.add_collect(sub)
    learning.add_data(sub)
    learning.add_checkpoint(sub)
    learning.add_pretrain(sub)
    learning.add_train(sub)
    learning.add_speedmap(sub)
    report.add_report(sub)
    return parser


def _version() -> str:
    from semloco import __version__

    return f"semloco {__version__}"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``semloco`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError, FileExistsError) as err:  # bad input: say what, not where
        print(f"semloco {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"semloco {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader (``head``, ``jq``) has gone: end quietly, as a Unix filter does; stdout is
        # pointed at /dev/null so the interpreter's final flush cannot raise again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
