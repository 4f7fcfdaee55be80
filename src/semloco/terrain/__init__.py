"""Semantic terrains: the class catalogue, trails, procedural textures and the MuJoCo world."""

from semloco.terrain.catalogue import TerrainClass, get_terrain, load_catalogue
from semloco.terrain.rugd import RUGD_CLASSES, colorize_labels
from semloco.terrain.texture import TextureSpec, make_texture
from semloco.terrain.trail import Segment, TrailSpec, generate_trail, list_trails, load_trail

__all__ = [
    "RUGD_CLASSES",
    "Segment",
    "TerrainClass",
    "TextureSpec",
    "TrailSpec",
    "colorize_labels",
    "generate_trail",
    "get_terrain",
    "list_trails",
    "load_catalogue",
    "load_trail",
    "make_texture",
]
