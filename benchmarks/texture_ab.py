"""Are the class textures of this tree the reference tree's, pixel for pixel, and how long do
they take to make?

Run it from the repository with the project's venv python::

    python benchmarks/texture_ab.py --ref-tree build/ref-5227cf5 [--sizes 64,256]
        [--seeds 0,7,2000000123] [--out FILE.json]

Both trees' ``semloco/terrain/texture.py`` are loaded side by side in this process (the module
imports only numpy) and make every class texture of this tree's catalogue for each seed and
size, alternately, old then new; the report holds whether every image is equal, the time each
tree took in all and per pattern, and the new/old ratio.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

from semloco.terrain import load_catalogue
from semloco.terrain import texture as new_texture


def _load(path: Path):
    spec = importlib.util.spec_from_file_location("ref_texture", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _ints(text: str) -> list[int]:
    return [int(v) for v in text.split(",") if v]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref-tree", type=Path, required=True, help="a checkout of the old commit")
    parser.add_argument("--sizes", default="64,256")
    parser.add_argument("--seeds", default="0,7,2000000123")
    parser.add_argument("--out", type=Path, default=Path("build/texture-ab.json"))
    args = parser.parse_args(argv)
    ref_file = args.ref_tree / "src" / "semloco" / "terrain" / "texture.py"
    if not ref_file.is_file():
        parser.error(f"no {ref_file}")
    old_texture = _load(ref_file)
    seconds = {"old": defaultdict(float), "new": defaultdict(float)}
    unequal = []
    for name, cls in load_catalogue().items():
        for seed in _ints(args.seeds):
            for size in _ints(args.sizes):
                images = {}
                for label, module in (("old", old_texture), ("new", new_texture)):
                    t0 = time.perf_counter()
                    images[label] = module.make_texture(cls.texture, seed, size)
                    seconds[label][cls.texture.pattern] += time.perf_counter() - t0
                if not (images["old"] == images["new"]).all():
                    unequal.append({"class": name, "seed": seed, "size": size})
    total = {label: sum(per.values()) for label, per in seconds.items()}
    report = {
        "what": "class textures of this tree against the reference tree's: equal pixel for pixel, "
        "and their cost",
        "command": ["python", "benchmarks/texture_ab.py", *(argv if argv is not None else sys.argv[1:])],
        "ref_tree": str(args.ref_tree),
        "images": sum(1 for _ in load_catalogue()) * len(_ints(args.seeds)) * len(_ints(args.sizes)),
        "all_equal": not unequal,
        "unequal": unequal,
        "seconds": {"old": round(total["old"], 3), "new": round(total["new"], 3)},
        "ratio": round(total["new"] / total["old"], 3),
        "seconds_per_pattern": {
            pattern: {"old": round(seconds["old"][pattern], 3), "new": round(seconds["new"][pattern], 3)}
            for pattern in seconds["old"]
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    old_s, new_s = total["old"], total["new"]
    print(f"all equal: {report['all_equal']}; {old_s:.2f} s → {new_s:.2f} s (ratio {report['ratio']})")
    return 0 if not unequal else 1


if __name__ == "__main__":
    sys.exit(main())
