"""A probe of `NavigatorConfig.max_range_m`: 5 m (the default) against 6 m, on generated fields.

Run it from the repository with the project's venv python, with the third round's checkpoint
at ``runs/i17p/speed_policy.pt`` (``docs/results/field/policy.json`` says how it is made)::

    python benchmarks/navigator_range_probe.py [--out build/navigator-range-probe.json]

Four fields from `semloco.terrain.field.generate_field` (seeds 101-104: dirt with five patches
of rock, deep grass or asphalt), none of them a benchmark field, on calibration terrain seeds:
the navigator walks each once with each range, two runs at a time.
"""

import argparse
import json
from multiprocessing import Pool
from pathlib import Path


def walk(args):
    """One walk to the goal; its time, failures and path."""
    import semloco  # noqa: F401  (before MuJoCo: the GL back end)
    from semloco.envs import make_field_env
    from semloco.perception.policy import SpeedPolicy
    from semloco.policies.navigation import NavigatorConfig, SpeedMapNavigator
    from semloco.terrain.field import generate_field
    from semloco.terrain.seeds import CALIBRATION

    field_seed, range_m = args
    field = generate_field(field_seed, ["dirt", "rock", "deep_grass", "asphalt"], patches=5)
    speed_policy = SpeedPolicy.from_checkpoint("runs/i17p/speed_policy.pt")
    nav = SpeedMapNavigator("navigator", speed_policy, NavigatorConfig(max_range_m=range_m))
    env = make_field_env(
        field=field,
        action_mode="skill",
        terrain_seed=CALIBRATION.seed(field_seed),
        image_size=tuple(speed_policy.image_size),
    )
    obs, info = env.reset(seed=0)
    nav.reset(env)
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(nav(obs, info))
    env.close()
    return {
        "field_seed": field_seed,
        "range_m": range_m,
        "time_s": round(info["time_s"], 3),
        "reached": info["goal_reached"],
        "failures": info["failures"],
        "path_m": round(info["path_length_m"], 3),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("build/navigator-range-probe.json"))
    args = parser.parse_args()
    jobs = [(s, r) for s in (101, 102, 103, 104) for r in (5.0, 6.0)]
    with Pool(2) as pool:
        runs = pool.map(walk, jobs)
    for run in runs:
        print(run)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    command = ["python", "benchmarks/navigator_range_probe.py", "--out", str(args.out)]
    report = {"command": command, "runs": runs}
    args.out.write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
