"""Camera images: a `Camera` protocol and `MujocoCamera`, the simulated RealSense of the A1.

Rendering is headless by default. `select_gl_backend` (called by ``import semloco``, before
MuJoCo is imported) picks EGL when no display is set — it also renders on the CPU through
Mesa — and OSMesa when EGL's library is absent; when a renderer cannot start,
`RenderBackendError` says what to install.
"""

from __future__ import annotations

import ctypes.util
import os
import sys
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from semloco.robot.a1 import FRONT_CAMERA

CULLED_GROUP = 4
"""Geom group a culled geom sits in while a frame's scene is built: MuJoCo's renderer draws
groups 0 to 2 by default (group 5 holds the foot plates, `semloco.terrain.foot_ground`)."""

_BOX_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def select_gl_backend(environ=os.environ, beside_viewer: bool = False) -> str | None:
    """Choose ``MUJOCO_GL`` for headless use; returns the choice (None: left to MuJoCo).

    Respects an existing ``MUJOCO_GL``; with a display, MuJoCo's default (GLFW) is kept unless
    ``beside_viewer``: the MuJoCo viewer then owns GLFW on its own thread and the camera renders
    through EGL or OSMesa (GLFW is not thread-safe: a second thread on it crashes or hangs).
    Takes effect only before MuJoCo is imported.
    """
    if environ.get("MUJOCO_GL"):
        return environ["MUJOCO_GL"]
    if not beside_viewer and (environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY")):
        return None
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(library):
            environ["MUJOCO_GL"] = backend
            environ.setdefault("PYOPENGL_PLATFORM", backend)
            return backend
    return None


class RenderBackendError(RuntimeError):
    """No OpenGL backend could create an offscreen context."""


_INSTALL_HINT = (
    "semloco renders headless through EGL (Mesa renders it on the CPU) or OSMesa. Install one, e.g. "
    "`apt-get install libegl1 libgl1-mesa-dri` (EGL) or `apt-get install libosmesa6` (OSMesa), "
    "or set MUJOCO_GL=egl|osmesa|glfw explicitly. MUJOCO_GL is now {gl!r}."
)
_IMPORT_ORDER_HINT = (
    "mujoco was imported before semloco, so it chose its GL back end before semloco could pick "
    "{gl!r} for this headless machine: import semloco before mujoco, or set MUJOCO_GL={gl} in "
    "the environment before Python starts."
)


_RENDERED_IN: list[int] = []
"""The process that made this interpreter's first MuJoCo GL context (empty until one renders):
a process forked from it inherits the GL library's state but not its threads, and a context
made there waits for them forever."""

FORK_HINT = (
    "this process was forked from one that had already rendered with MuJoCo, and a GL context "
    "made after such a fork hangs; start worker processes with the 'spawn' context instead "
    "(gym.make_vec(..., vectorization_mode='async', vector_kwargs={'context': 'spawn'}), or "
    "multiprocessing.get_context('spawn')), or render nothing in the parent before forking"
)


def _check_not_forked_after_rendering() -> None:
    if _RENDERED_IN and _RENDERED_IN[0] != os.getpid():
        raise RenderBackendError(FORK_HINT)


def _render_hint() -> str:
    gl = os.environ.get("MUJOCO_GL")
    gl_module = sys.modules.get("mujoco.rendering.classic.gl_context")
    chosen = getattr(gl_module, "_MUJOCO_GL", None) if gl_module is not None else None
    if gl and chosen is not None and chosen != gl.lower().strip():
        return _IMPORT_ORDER_HINT.format(gl=gl)
    return _INSTALL_HINT.format(gl=gl)


@dataclass
class CameraFrame:
    """One camera frame.

    Attributes
    ----------
    rgb : (H, W, 3) uint8.
    labels : (H, W) int32 RUGD class ids, when requested.
    depth : (H, W) float32 metres along the optical axis, when requested.
    t_s : time of the frame.
    """

    rgb: np.ndarray
    labels: np.ndarray | None = None
    depth: np.ndarray | None = None
    t_s: float = 0.0


@runtime_checkable
class Camera(Protocol):
    """A source of camera frames (the simulated front camera, or a real RealSense)."""

    width: int
    height: int

    def read(self, labels: bool = False, depth: bool = False) -> CameraFrame:
        """The current frame; ``labels`` / ``depth`` add those channels where supported."""
        ...

    def close(self) -> None: ...


class MujocoCamera:
    """Renders a named MuJoCo camera (RGB, and on request RUGD labels and depth).

    Shadows and reflections are off (they cost ~10× on a CPU renderer). Height-field tiles
    rewritten by a `semloco.terrain.world.TiledWorld` are re-uploaded before the next render.

    Parameters
    ----------
    model, data : the simulation.
    camera : camera name (`semloco.robot.a1.FRONT_CAMERA` on the A1, ``chase`` in a terrain world).
    width, height : image size in pixels (default 424×240, the paper's).
    geom_labels : (ngeom,) RUGD id of each geom, for label images.
    background_label : label of pixels that hit no geom (the sky).
    hfield_versions : per-hfield rewrite counters (from `TiledWorld`), to know what to upload.
    samples : multisampling (MSAA) samples of the offscreen buffer; None keeps the model's
        ``visual/quality/offsamples`` (MuJoCo's default 4). On a CPU renderer 4 samples cost
        1.9× the frame (`docs/env.md`).
    cull_geoms : geom ids (the streamed terrain tiles) left out of a frame's scene when their
        bounding box lies wholly outside the camera's view, and whose height fields are
        uploaded only once they come into it. The frame is the same pixel for pixel (a CPU
        renderer draws every triangle it is given, seen or not).
    """

    def __init__(
        self,
        model,
        data,
        camera: str = FRONT_CAMERA,
        width: int = 424,
        height: int = 240,
        geom_labels: np.ndarray | None = None,
        background_label: int = 7,
        hfield_versions: np.ndarray | None = None,
        samples: int | None = None,
        cull_geoms: np.ndarray | None = None,
    ):
        import mujoco

        if samples is not None and not (isinstance(samples, int) and 0 <= samples <= 16):
            raise ValueError(f"camera samples must be an integer in 0...16 (or None), got {samples!r}")

        if not (16 <= width <= model.vis.global_.offwidth and 16 <= height <= model.vis.global_.offheight):
            raise ValueError(
                f"camera size {width}x{height} outside 16...{model.vis.global_.offwidth}x"
                f"{model.vis.global_.offheight} (the model's offscreen buffer)"
            )
        self._camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if self._camera_id < 0:
            raise ValueError(f"model has no camera named {camera!r}")
        self._mujoco = mujoco
        self.model, self.data, self.camera = model, data, camera
        self.width, self.height = width, height
        model_samples = model.vis.quality.offsamples
        if samples is not None:  # read when the renderer's context is made, then restored
            model.vis.quality.offsamples = samples
        _check_not_forked_after_rendering()
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
            _RENDERED_IN[:] = _RENDERED_IN or [os.getpid()]
        except Exception as err:  # GL back ends fail with many exception types
            raise RenderBackendError(f"{_render_hint()} ({type(err).__name__}: {err})") from err
        finally:
            model.vis.quality.offsamples = model_samples
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = True
        self.geom_labels = geom_labels if geom_labels is not None else np.zeros(model.ngeom, np.int32)
        self.background_label = background_label
        self._hfield_versions = hfield_versions
        self._uploaded = np.full(model.nhfield, -1, dtype=np.int64)
        cull = np.zeros(0, int) if cull_geoms is None else np.asarray(cull_geoms, int)
        if cull.size and not (np.all(cull >= 0) and np.all(cull < model.ngeom)):
            raise ValueError(f"cull_geoms must be geom ids in 0...{model.ngeom - 1}")
        self.cull_geoms = cull  # an empty array switches culling off

    def outside_view(self) -> np.ndarray:
        """The ids among ``cull_geoms`` whose bounding box lies wholly outside the view: beyond
        one of the four side planes of the camera's frustum, or behind it."""
        g = self.cull_geoms
        if not g.size:
            return g
        m, d = self.model, self.data
        aabb = m.geom_aabb[g]  # centre and half sizes, in the geom's frame
        corners = aabb[:, None, :3] + aabb[:, None, 3:] * _BOX_CORNERS
        rotations = d.geom_xmat[g].reshape(-1, 3, 3)
        world = d.geom_xpos[g][:, None, :] + np.einsum("nij,nkj->nki", rotations, corners)
        cam = (world - d.cam_xpos[self._camera_id]) @ d.cam_xmat[self._camera_id].reshape(3, 3)
        x, y, depth = cam[..., 0], cam[..., 1], -cam[..., 2]  # a MuJoCo camera looks along −z
        tan_y = np.tan(np.radians(m.cam_fovy[self._camera_id]) / 2)
        tan_x = tan_y * self.width / self.height
        out = (
            np.all(x > depth * tan_x, axis=1)
            | np.all(x < -depth * tan_x, axis=1)
            | np.all(y > depth * tan_y, axis=1)
            | np.all(y < -depth * tan_y, axis=1)
            | np.all(depth < 0, axis=1)
        )
        return g[out]

    def _upload_changed_hfields(self, culled: np.ndarray) -> None:
        if self._hfield_versions is None:
            return
        changed = self._hfield_versions != self._uploaded
        hfields = culled[self.model.geom_type[culled] == self._mujoco.mjtGeom.mjGEOM_HFIELD]
        changed[self.model.geom_dataid[hfields]] = False  # uploaded once in view
        changed = np.flatnonzero(changed)
        if changed.size:
            r = self._renderer
            r._gl_context.make_current()  # mujoco.Renderer has no public upload call
            for hf in changed:
                self._mujoco.mjr_uploadHField(self.model, r._mjr_context, int(hf))
            self._uploaded[changed] = self._hfield_versions[changed]

    def read(self, labels: bool = False, depth: bool = False) -> CameraFrame:
        culled = self.outside_view()
        self._upload_changed_hfields(culled)
        r = self._renderer
        groups = self.model.geom_group[culled].copy()
        self.model.geom_group[culled] = CULLED_GROUP  # read only while the scene is built
        try:
            r.update_scene(self.data, camera=self.camera)
        finally:
            self.model.geom_group[culled] = groups
        frame = CameraFrame(rgb=r.render(), t_s=float(self.data.time))
        if labels:
            r.enable_segmentation_rendering()
            seg = r.render()
            r.disable_segmentation_rendering()
            geom = seg[..., 1] == self._mujoco.mjtObj.mjOBJ_GEOM
            ids = np.clip(seg[..., 0], 0, self.model.ngeom - 1)
            frame.labels = np.where(geom, self.geom_labels[ids], self.background_label).astype(np.int32)
        if depth:
            r.enable_depth_rendering()
            frame.depth = r.render().astype(np.float32)
            r.disable_depth_rendering()
        return frame

    def close(self) -> None:
        if _RENDERED_IN and _RENDERED_IN[0] != os.getpid():
            return  # a renderer inherited across a fork: freeing its context here would hang
        self._renderer.close()
