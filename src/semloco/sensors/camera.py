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


def _ids(ids, count: int, name: str, kind: str) -> np.ndarray:
    out = np.zeros(0, int) if ids is None else np.asarray(ids, int)
    if out.size and not (np.all(out >= 0) and np.all(out < count)):
        raise ValueError(f"{name} must be {kind} ids in 0...{count - 1}")
    return out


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

    Reflections are off, and shadows unless asked for (they cost most on a CPU renderer). Height-field tiles
    rewritten by a `semloco.terrain.world.TiledWorld` are re-uploaded before the next render.

    A frame is one scene update and one draw per channel, the pixels those of
    ``mujoco.Renderer.render`` bit for bit: the offscreen buffer is made at the camera's size
    (not the model's ``offwidth`` × ``offheight``: a little less for a CPU renderer to do each
    frame), the RGB and segment draws are read back into buffers made once, and a label image
    is one table look-up from the segment colours.

    Parameters
    ----------
    model, data : the simulation.
    camera : camera name (`semloco.robot.a1.FRONT_CAMERA` on the A1, ``chase`` in a terrain world).
    width, height : image size in pixels (default 424×240, the paper's); at most the model's
        offscreen buffer.
    geom_labels : (ngeom,) RUGD id of each geom, for label images.
    background_label : label of pixels that hit no geom (the sky).
    hfield_versions : per-hfield rewrite counters (from `TiledWorld`), to know what to upload.
    samples : multisampling (MSAA) samples of the offscreen buffer; None keeps the model's
        ``visual/quality/offsamples`` (MuJoCo's default 4). On a CPU renderer 4 samples cost
        1.9× the frame (`docs/env.md`).
    cull_geoms : geom ids (the streamed terrain tiles, the robot's own geoms) left out of a
        frame's scene when their bounding box lies wholly outside the camera's view, and
        whose height fields are uploaded only once they come into it. The frame is the same
        pixel for pixel (a CPU renderer draws every triangle it is given, seen or not).
    cull_sites : site ids left out of a frame's scene when wholly outside the view (the
        robot's IMU and foot sites, drawn as small spheres), likewise.
    shadows : draw the shadows of lights that cast them (the model's ``shadowsize`` must be
        above 0); off by default, a CPU renderer's costliest effect.
    fog : fade the scene into the model's fog colour between its ``fogstart`` and ``fogend``.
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
        cull_sites: np.ndarray | None = None,
        shadows: bool = False,
        fog: bool = False,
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
        self.geom_labels = geom_labels if geom_labels is not None else np.zeros(model.ngeom, np.int32)
        self.background_label = background_label
        self._hfield_versions = hfield_versions
        self._uploaded = np.full(model.nhfield, -1, dtype=np.int64)
        self.cull_geoms = _ids(cull_geoms, model.ngeom, "cull_geoms", "geom")  # empty: no culling
        self.cull_sites = _ids(cull_sites, model.nsite, "cull_sites", "site")
        self._option = mujoco.MjvOption()  # mujoco.Renderer's default
        self._view = mujoco.MjvCamera()
        self._view.type, self._view.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, self._camera_id
        self._rgb = np.empty((height, width, 3), np.uint8)  # read-back buffers, bottom row first
        self._segments = np.empty((height, width, 3), np.uint8)
        self._renderer = self._make_renderer(samples, shadows, fog)

    def _make_renderer(self, samples: int | None, shadows: bool, fog: bool):
        """A ``mujoco.Renderer`` with an offscreen buffer of the camera's size and ``samples``
        (the model's settings are read when its context is made, then restored)."""
        mujoco, vis = self._mujoco, self.model.vis
        saved = vis.quality.offsamples, vis.global_.offwidth, vis.global_.offheight
        if samples is not None:
            vis.quality.offsamples = samples
        vis.global_.offwidth, vis.global_.offheight = self.width, self.height
        _check_not_forked_after_rendering()
        try:
            renderer = mujoco.Renderer(self.model, height=self.height, width=self.width)
            _RENDERED_IN[:] = _RENDERED_IN or [os.getpid()]
        except Exception as err:  # GL back ends fail with many exception types
            raise RenderBackendError(f"{_render_hint()} ({type(err).__name__}: {err})") from err
        finally:
            vis.quality.offsamples, vis.global_.offwidth, vis.global_.offheight = saved
        flags = renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
        flags[mujoco.mjtRndFlag.mjRND_FOG] = fog
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = True
        return renderer

    def outside_view(self) -> np.ndarray:
        """The ids among ``cull_geoms`` whose bounding box lies wholly outside the view: beyond
        one of the four side planes of the camera's frustum, or behind it."""
        g, m, d = self.cull_geoms, self.model, self.data
        if not g.size:
            return g
        aabb = m.geom_aabb[g]  # centre and half sizes, in the geom's frame
        return g[self._outside(aabb[:, :3], aabb[:, 3:], d.geom_xpos[g], d.geom_xmat[g])]

    def sites_outside_view(self) -> np.ndarray:
        """The ids among ``cull_sites`` wholly outside the view (as `outside_view`), each in a
        box of half side the sum of its sizes (which holds a site of any shape)."""
        s, m, d = self.cull_sites, self.model, self.data
        if not s.size:
            return s
        half = np.repeat(m.site_size[s].sum(axis=1, keepdims=True), 3, axis=1)
        return s[self._outside(np.zeros_like(half), half, d.site_xpos[s], d.site_xmat[s])]

    def _outside(self, centre, half, xpos, xmat) -> np.ndarray:
        """Which boxes (``centre`` and ``half`` sizes in frames at ``xpos``, ``xmat``) lie wholly
        beyond one side plane of the camera's frustum, or behind it."""
        corners = centre[:, None, :] + half[:, None, :] * _BOX_CORNERS
        world = xpos[:, None, :] + np.matmul(corners, xmat.reshape(-1, 3, 3).transpose(0, 2, 1))
        d, cam = self.data, self._camera_id
        local = (world - d.cam_xpos[cam]) @ d.cam_xmat[cam].reshape(3, 3)
        x, y, depth = local[..., 0], local[..., 1], -local[..., 2]  # a MuJoCo camera looks along −z
        tan_y = np.tan(np.radians(self.model.cam_fovy[cam]) / 2)
        tan_x = tan_y * self.width / self.height
        return (
            np.all(x > depth * tan_x, axis=1)
            | np.all(x < -depth * tan_x, axis=1)
            | np.all(y > depth * tan_y, axis=1)
            | np.all(y < -depth * tan_y, axis=1)
            | np.all(depth < 0, axis=1)
        )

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

    def _update_scene(self) -> None:
        """The scene of this instant, what is culled left out (`outside_view`)."""
        mujoco, m = self._mujoco, self.model
        culled, sites = self.outside_view(), self.sites_outside_view()
        self._upload_changed_hfields(culled)
        groups, site_groups = m.geom_group[culled].copy(), m.site_group[sites].copy()
        m.geom_group[culled], m.site_group[sites] = CULLED_GROUP, CULLED_GROUP  # read by the scene only
        every = mujoco.mjtCatBit.mjCAT_ALL.value
        try:
            mujoco.mjv_updateScene(m, self.data, self._option, None, self._view, every, self._renderer.scene)
        finally:
            m.geom_group[culled], m.site_group[sites] = groups, site_groups

    def _draw(self, out: np.ndarray) -> np.ndarray:
        """Draw the scene and read its colours into ``out`` ((H, W, 3) uint8); ``out`` upright
        (a view: EGL, OSMesa and GLFW read the bottom row first, as ``mujoco.Renderer`` flips)."""
        mujoco, r = self._mujoco, self._renderer
        if r._gl_context is not None:  # mujoco.Renderer has no public call to draw into a buffer
            r._gl_context.make_current()
        mujoco.mjr_render(r._rect, r.scene, r._mjr_context)
        mujoco.mjr_readPixels(out, None, r._rect, r._mjr_context)
        return out[::-1] if r._gl_context is not None else out

    def _labels(self) -> np.ndarray:
        """The (H, W) int32 RUGD labels of the scene: drawn in segment colours (scene index + 1,
        0 where no geom is hit), each colour mapped to its geom's label by one table look-up."""
        mujoco, scene = self._mujoco, self._renderer.scene
        flags = scene.flags.copy()
        scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        try:
            colours = self._draw(self._segments)
        finally:
            np.copyto(scene.flags, flags)
        table = np.full(scene.ngeom + 1, self.background_label, np.int32)  # what sites and the sky show
        for g in scene.geoms[: scene.ngeom]:
            if g.segid != -1 and g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                table[g.segid + 1] = self.geom_labels[g.objid]
        ids = colours.astype(np.int32)
        return table[ids[..., 0] | ids[..., 1] << 8 | ids[..., 2] << 16]

    def read(self, labels: bool = False, depth: bool = False) -> CameraFrame:
        """The frame of this instant; ``labels`` / ``depth`` add those channels. Its arrays are
        its own (the read-back buffers are copied out)."""
        self._update_scene()
        frame = CameraFrame(rgb=self._draw(self._rgb).copy(), t_s=float(self.data.time))
        if labels:
            frame.labels = self._labels()
        if depth:
            r = self._renderer
            r.enable_depth_rendering()
            frame.depth = r.render().astype(np.float32)
            r.disable_depth_rendering()
        return frame

    def close(self) -> None:
        if _RENDERED_IN and _RENDERED_IN[0] != os.getpid():
            return  # a renderer inherited across a fork: freeing its context here would hang
        self._renderer.close()
