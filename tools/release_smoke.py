"""The installed package as a user gets it: imported from site-packages, every env id made and stepped.

Run by tools/release_check.sh with the clean venv's python, from a folder outside the checkout:
``semloco`` must come from site-packages (not from a source tree), its version must be the
installed metadata's, its data folders the installed ones, and each id of
`semloco.envs.ENV_IDS` must build with ``gym.make`` (camera off), reset and take one step.
"""

from __future__ import annotations

import math
import sys
import time
from importlib import metadata
from pathlib import Path


def check_install() -> None:
    import semloco
    from semloco import resources

    where = Path(semloco.__file__).resolve()
    assert "site-packages" in where.parts, f"semloco imported from {where}, not from site-packages"
    installed = metadata.version("semloco")
    assert semloco.__version__ == installed, f"__version__ {semloco.__version__}, metadata {installed}"
    for kind in ("assets", "envs", "train"):
        folder = resources.data_path(kind)
        assert folder.is_relative_to(where.parent / "_data"), f"{kind} read from {folder}"
    assert resources.a1_model_path().is_file()
    assert resources.default_segmentation_checkpoint().is_file()
    print(f"semloco {installed} from {where.parent}")


def check_env_ids() -> None:
    import gymnasium as gym

    from semloco.envs import ENV_IDS

    for env_id in ENV_IDS:
        t = time.perf_counter()
        env = gym.make(env_id, camera=False)
        try:
            env.reset(seed=0)
            env.action_space.seed(0)
            obs, reward, *_ = env.step(env.action_space.sample())
        finally:
            env.close()
        assert env.observation_space.contains(obs), f"{env_id}: observation outside its space"
        assert math.isfinite(float(reward)), f"{env_id}: reward {reward!r}"
        print(f"{env_id}: reset and one step ({time.perf_counter() - t:.1f} s)")


def main() -> int:
    check_install()
    check_env_ids()
    return 0


if __name__ == "__main__":
    sys.exit(main())
