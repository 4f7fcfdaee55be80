"""Evaluation terrain never repeats a demonstration's: seed ranges, textures and bump tiles."""

import hashlib

import numpy as np
import pytest

from semloco.bench.trail import TrailRun
from semloco.demos.collect import collect, demonstration_terrain_seed
from semloco.terrain import load_catalogue, load_trail, make_texture
from semloco.terrain.layouts import TrailLayout, WorldConfig
from semloco.terrain.seeds import CALIBRATION, DEMONSTRATION, EVALUATION, check_in
from semloco.terrain.world import texture_seed

# what `semloco reproduce` and `semloco demo` record: seed 0 on the two training trails
# (about 20 walks for 7239 frames), seed 1 on the validation trail (2 walks for 700)
DEMO_WALKS = [
    *((["mixed_train_a", "mixed_train_b"][w % 2], demonstration_terrain_seed(0, w)) for w in range(24)),
    *(("mixed_val", demonstration_terrain_seed(1, w)) for w in range(4)),
]
BENCH_SEEDS = (0, 1, 2)  # semloco bench trail --repeats 3


def _digest(array) -> str:
    return hashlib.sha256(array.tobytes()).hexdigest()


def _textures(trail: str, terrain_seed: int, only: set[str], cat) -> set[str]:
    """Hashes of the world's class textures (16 px) of the classes in ``only``."""
    names = load_trail(trail, cat).terrains()
    return {
        _digest(make_texture(cat[name].texture, texture_seed(terrain_seed, ci, v), 16))
        for ci, name in enumerate(names)
        if name in only
        for v in range(WorldConfig().texture_variants)
    }


def _bump_tiles(trail: str, terrain_seed: int, cat) -> set[str]:
    """Hashes of the bumps (heights less the trail's altitude) of every tile that has bumps."""
    spec, cfg = load_trail(trail, cat), WorldConfig()
    layout = TrailLayout(spec, cat, terrain_seed, cfg)
    out = set()
    for tile in range(int(spec.length_m / cfg.tile_length_m)):
        xs = tile * cfg.tile_length_m + np.linspace(0.0, cfg.tile_length_m, cfg.ncol)
        bumps = (layout.tile_heights(tile) - spec.altitude(xs)[None, :]).round(12)
        if bumps.any():  # tiles of flat classes are the same for every seed: nothing seeded
            out.add(_digest(bumps))
    return out


def test_no_texture_or_bump_tile_of_the_trail_bench_is_one_of_the_demonstrations():
    cat = load_catalogue()
    bench = [TrailRun("fixed-slow", "paper_test_trail", k).terrain_seed for k in BENCH_SEEDS]
    assert all(s in EVALUATION for s in bench) and all(s in DEMONSTRATION for _, s in DEMO_WALKS)
    shared = set(load_trail("paper_test_trail", cat).terrains())
    demo_tex = set().union(*(_textures(t, s, shared, cat) for t, s in DEMO_WALKS))
    bench_tex = set().union(*(_textures("paper_test_trail", s, shared, cat) for s in bench))
    assert len(bench_tex) == 3 * 4 * 3 and len(demo_tex) > 200
    assert not demo_tex & bench_tex
    demo_tiles = set().union(*(_bump_tiles(t, s, cat) for t, s in DEMO_WALKS))
    bench_tiles = set().union(*(_bump_tiles("paper_test_trail", s, cat) for s in bench))
    assert len(bench_tiles) > 1000 and len(demo_tiles) > 1000
    assert not demo_tiles & bench_tiles
    # the check can see a repeat: the demonstrations' own seed gives the same textures and tiles
    assert _textures("mixed_train_a", 0, shared, cat) <= demo_tex
    assert _bump_tiles("mixed_train_a", 0, cat) <= demo_tiles


def test_benchmark_seeds_map_into_their_ranges_and_stray_seeds_are_refused(tmp_path):
    assert TrailRun("fixed-slow", "grass", 2).terrain_seed == EVALUATION.start + 2
    with pytest.raises(ValueError, match="evaluation seed must be within"):
        TrailRun("fixed-slow", "grass", -1)
    with pytest.raises(ValueError, match="lies in the evaluation range, not in the demonstration"):
        check_in(DEMONSTRATION, EVALUATION.seed(7), "a walk")
    with pytest.raises(ValueError, match="lies in the calibration range"):
        check_in(EVALUATION, CALIBRATION.seed(0), "a run")
    # 20 000 · 100 003 ≈ 2.000 06 · 10⁹: the evaluation range, refused before any walking
    with pytest.raises(ValueError, match="terrain seed 2000060000 lies in the evaluation range"):
        collect(tmp_path / "demos", ["grass"], 1, seed=20_000, progress=False)
    assert not (tmp_path / "demos").exists()
