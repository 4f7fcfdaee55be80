"""The front camera's frames against ``mujoco.Renderer``'s plain render of the same instant."""

import mujoco
import numpy as np
import pytest

from semloco.envs import make_field_env, make_terrain_env
from semloco.robot.a1 import FRONT_CAMERA
from semloco.sensors.camera import MujocoCamera


class PlainRender:
    """``mujoco.Renderer`` at the model's offscreen buffer, every geom and site in the scene,
    every height field uploaded before each frame, labels by `Renderer.render`'s segmentation:
    how the camera drew before its buffers, culling and label table."""

    def __init__(self, model, data, width: int, height: int, samples: int, geom_labels, background: int):
        self.model, self.data = model, data
        self.geom_labels, self.background = geom_labels, background
        kept = model.vis.quality.offsamples
        model.vis.quality.offsamples = samples
        try:
            self.renderer = mujoco.Renderer(model, height=height, width=width)
        finally:
            model.vis.quality.offsamples = kept
        flags = self.renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = True

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        r, m = self.renderer, self.model
        r._gl_context.make_current()
        for hf in range(m.nhfield):
            mujoco.mjr_uploadHField(m, r._mjr_context, hf)
        r.update_scene(self.data, camera=FRONT_CAMERA)
        rgb = r.render()
        r.enable_segmentation_rendering()
        seg = r.render()
        r.disable_segmentation_rendering()
        ids = np.clip(seg[..., 0], 0, m.ngeom - 1)
        geom = seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)  # an int: numpy compares an enum pixel by pixel
        labels = np.where(geom, self.geom_labels[ids], self.background)
        return rgb, labels.astype(np.int32)

    def close(self) -> None:
        self.renderer.close()


def _walk_against_plain(env, steps: int, action) -> int:
    """Step ``env`` and compare its camera's frame with the plain render, step by step; how
    many geoms and sites the camera culled in all."""
    w, size = env.world, env.config.image_size
    plain = PlainRender(
        w.model, env.robot.data, *size, env.config.camera_samples, w.geom_labels, w.background_label()
    )
    culled = 0
    try:
        for k in range(steps):
            env.step(action(k))
            frame = env.camera.read(labels=True)
            rgb, labels = plain.read()
            np.testing.assert_array_equal(frame.rgb, rgb)
            np.testing.assert_array_equal(frame.labels, labels)
            assert frame.rgb.flags.c_contiguous and frame.labels.dtype == np.int32
            culled += len(env.camera.outside_view()) + len(env.camera.sites_outside_view())
    finally:
        plain.close()
    return culled


@pytest.mark.parametrize("samples", [0, 4])
def test_trail_frames_are_the_plain_render_pixel_for_pixel(samples):
    e = make_terrain_env(trail="mixed_short", image_size=(96, 64), camera_samples=samples)
    try:
        e.reset(seed=1)
        # weaving, so that tiles come into view and are rewritten ahead of the robot
        culled = _walk_against_plain(e, 14, lambda k: np.array([1.0, 0.4 if k % 4 < 2 else -0.4], np.float32))
        assert culled > 0
        assert e.camera._renderer._mjr_context.offWidth == 96  # the buffer at the frame's size
    finally:
        e.close()


def test_field_frames_are_the_plain_render_pixel_for_pixel():
    e = make_field_env(field="road_around_deep_grass", image_size=(96, 64))
    try:
        e.reset(seed=0)
        culled = _walk_against_plain(e, 6, lambda k: np.array([1.0, 0.6 if k < 3 else -0.6], np.float32))
        assert culled > 0
    finally:
        e.close()


def test_a_frame_owns_its_arrays():
    e = make_terrain_env(trail="mixed_short", image_size=(64, 48), segmentation=True)
    try:
        e.reset(seed=0)
        first = e.camera.read(labels=True)
        kept = first.rgb.copy(), first.labels.copy()
        e.step(np.array([1.0, 0.0], np.float32))
        second = e.camera.read(labels=True)
        assert not np.shares_memory(first.rgb, second.rgb)
        np.testing.assert_array_equal(first.rgb, kept[0])
        np.testing.assert_array_equal(first.labels, kept[1])
    finally:
        e.close()


def test_making_a_camera_leaves_the_model_settings_as_they_were():
    e = make_terrain_env(trail="mixed_short", camera=False)
    try:
        vis = e.world.model.vis
        before = vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples
        cam = MujocoCamera(e.world.model, e.robot.data, FRONT_CAMERA, 64, 48, samples=2)
        cam.close()
        assert (vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples) == before
    finally:
        e.close()
