"""``semloco bench``: every benchmark subcommand, assembled here in their listed order.

The walking benchmarks are in `semloco.cli.bench.walking`, the perception ones in
`semloco.cli.bench.perception`, the navigation one in `semloco.cli.bench.navigation`, the fall
forensics (``explain``) in `semloco.cli.bench.forensics`, the versioned suites in
`semloco.cli.bench.suites`, the env's cost in `semloco.cli.bench.env_cost`.
"""

from __future__ import annotations

from semloco.cli.bench import env_cost, forensics, navigation, perception, suites, walking

# the order of `semloco bench --help`
_SUBCOMMANDS = (
    walking.add_perf,
    walking.add_scenarios,
    walking.add_sweep,
    walking.add_wedges,
    perception.add_looks,
    env_cost.add_env,
    walking.add_udp,
    perception.add_policy,
    perception.add_ablation,
    perception.add_perception,
    perception.add_segmentation,
    walking.add_trail,
    walking.add_unseen,
    navigation.add_field,
    suites.add_suite,
    forensics.add_explain,
)


def add_bench(sub) -> None:
    """Add ``semloco bench`` and all its subcommands."""
    p = sub.add_parser("bench", help="benchmarks")
    bench = p.add_subparsers(dest="bench", required=True)
    for add in _SUBCOMMANDS:
        add(bench)
