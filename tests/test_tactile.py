"""The GelSight-like tactile sensor: images come from the contact, the groove shows where the
peg sits, and no contact gives the background."""

from __future__ import annotations

import math

import numpy as np
import pytest

from insertctl.objects.library import PACKAGE_OBJECTS, load_library
from insertctl.scene.tactile import Face, GelSight, GelSightParams

PEGS = load_library(PACKAGE_OBJECTS)
PEG_M = Face.of(PEGS["tactile_peg_m"])
PEG_L = Face.of(PEGS["tactile_peg_l"])  # its 27 mm face fills the pad at these offsets


def _bar_centre(image: np.ndarray, background: np.ndarray, axis: int, coords: np.ndarray) -> float:
    """Where the groove's bar across `axis` sits (mm): the centroid of the image's change from
    the background, summed along that axis (the other bar adds a near-constant floor)."""
    change = np.abs(image.astype(float) - background.astype(float)).sum(axis=(2, axis))
    change -= np.median(change)
    change[change < 0] = 0
    return float((coords * change).sum() / change.sum())


@pytest.mark.parametrize("u_mm,v_mm", [(2.5, 0.0), (-2.0, 1.5), (1.0, -2.5)])
def test_the_groove_in_the_image_moves_with_the_pegs_offset(u_mm, v_mm):
    """Sign and scale: the groove's bars move in the image by the peg's offset in the pad."""
    sensor = GelSight(GelSightParams(noise_std=0.0))
    cols, rows = sensor.u[0], sensor.v[:, 0]

    def centre(u, v):
        deformation = sensor.depth(PEG_L, u, v, 0.0, sensor.indentation(20.0))
        image = sensor.image(deformation, None)
        return (
            _bar_centre(image, sensor.background, 0, cols),
            _bar_centre(image, sensor.background, 1, rows),
        )

    (u0, v0), (u1, v1) = centre(0.0, 0.0), centre(u_mm, v_mm)
    assert abs(u0) < 0.3 and abs(v0) < 0.3  # centred, to a third of the groove's width
    assert u1 - u0 == pytest.approx(u_mm, abs=0.15)
    assert v1 - v0 == pytest.approx(v_mm, abs=0.15)


def test_no_contact_gives_the_background_image():
    sensor = GelSight(GelSightParams(noise_std=0.0))
    untouched = sensor.depth(PEG_M, 0.0, 0.0, 0.3, sensor.indentation(0.0))
    assert not untouched.any()
    np.testing.assert_array_equal(sensor.image(untouched, None), sensor.background)
    far = sensor.depth(PEG_M, 40.0, 0.0, 0.0, 1.0)  # the face is off the pad
    np.testing.assert_array_equal(sensor.image(far, None), sensor.background)


def test_the_indentation_follows_the_normal_force_up_to_its_limit():
    sensor = GelSight()
    assert sensor.indentation(10.0) == pytest.approx(0.5)
    assert sensor.indentation(1000.0) == sensor.p.max_indent_mm
    deep = sensor.depth(PEG_M, 0.0, 0.0, 0.0, 50.0)
    assert deep.max() == pytest.approx(sensor.p.gel_thickness_mm)  # clipped to the gel


def test_face_edges_are_anti_aliased_and_the_groove_is_shallower():
    sensor = GelSight()
    small = Face(10.0, 8.0, 2.0, 1.5)  # the whole face in view
    d = sensor.depth(small, 0.3, -0.2, 0.2, 1.0)
    values = np.unique(np.round(d, 6))
    assert ((values > 0) & (values < 1.0)).sum() > 10  # partial coverage along the edges
    assert d[sensor.v.shape[0] // 2, :].min() == 0.0  # the groove (1.5 mm) is deeper than 1 mm
    assert (d == 1.0).sum() > 0.3 * (d > 0).sum()


def test_a_cross_cannot_tell_plus_from_minus_45_degrees_on_a_face_that_fills_the_pad():
    """Documents the 4-fold ambiguity: centred on peg L's face the images at ±45° are equal;
    on peg M's the face's edges reach into the pad's corners and tell them apart."""
    sensor = GelSight()

    def at(face, deg):
        return sensor.depth(face, 0.0, 0.0, math.radians(deg), 1.0)

    np.testing.assert_allclose(at(PEG_L, 45), at(PEG_L, -45), atol=1e-9)
    assert not np.allclose(at(PEG_M, 45), at(PEG_M, -45))


def test_same_seed_same_image():
    sensor = GelSight()
    d = sensor.depth(PEG_M, 1.0, 0.5, 0.1, 0.8)
    a = sensor.image(d, np.random.default_rng(3))
    b = sensor.image(d, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    assert a.dtype == np.uint8 and a.shape == (240, 320, 3)


def _camera_deformation(
    sensor: GelSight, face: Face, u0: float, v0: float, theta: float, indent: float
):
    """The gel's deformation as pybullet's CPU camera behind the pad sees the face: the face
    built from visual boxes (a base slab under the groove and four corner blocks around it),
    a perspective camera 100 mm behind the pad looking through it."""
    from insertctl.scene.client import BulletClient

    mm, p = 1e-3, sensor.p
    t, d, w = 5.0, face.groove_depth, face.groove_width
    qx, qy = (face.width / 2 + w / 2) / 2, (face.height / 2 + w / 2) / 2  # corner centres
    hx, hy = (face.width / 2 - w / 2) / 2, (face.height / 2 - w / 2) / 2
    boxes = [((0, 0, -indent + (d + t) / 2), (face.width / 2, face.height / 2, (t - d) / 2))]
    boxes += [((sx * qx, sy * qy, -indent + d / 2), (hx, hy, d / 2)) for sx in (-1, 1) for sy in (-1, 1)]  # fmt: skip
    with BulletClient() as c:
        orn = c.getQuaternionFromEuler([0, 0, theta])
        vis = c.createVisualShapeArray(
            [c.GEOM_BOX] * len(boxes),
            halfExtents=[[h * mm for h in half] for _, half in boxes],
            visualFramePositions=[[x * mm for x in pos] for pos, _ in boxes],
        )
        c.createMultiBody(0, -1, vis, basePosition=[u0 * mm, v0 * mm, 0], baseOrientation=orn)
        near, far, back = 95.0, 105.0, 100.0
        view = c.computeViewMatrix([0, 0, -back * mm], [0, 0, 0], [0, -1, 0])
        fov = math.degrees(2 * math.atan(p.pad_height_mm / 2 / back))
        proj = c.computeProjectionMatrixFOV(
            fov, p.pad_width_mm / p.pad_height_mm, near * mm, far * mm
        )
        _, _, _, zbuf, _ = c.getCameraImage(
            p.width_px, p.height_px, view, proj, renderer=c.ER_TINY_RENDERER
        )
    z_eye = far * near / (far - (far - near) * np.asarray(zbuf).reshape(p.height_px, p.width_px))
    return np.clip(back - z_eye, 0.0, p.gel_thickness_mm)  # how far in front of the pad


@pytest.mark.parametrize(
    "face,u0,v0,deg", [(PEG_M, 0.0, 0.0, 0.0), (PEG_M, 3.0, -1.0, 20.0), (PEG_L, -1.5, 2.0, -35.0)]
)
def test_the_analytic_raster_agrees_with_pybullets_camera_behind_the_pad(face, u0, v0, deg):
    """The contact and groove masks of the two agree on all but 2 % of the pixels (the
    camera's perspective and its edge sampling)."""
    sensor = GelSight()
    indent = 1.0
    raster = sensor.depth(face, u0, v0, math.radians(deg), indent)
    camera = _camera_deformation(sensor, face, u0, v0, math.radians(deg), indent)
    shifted = sensor.depth(face, u0 + 0.5, v0, math.radians(deg), indent)
    for level in (0.25, 0.75):  # outside the face / in the groove, against pressed
        seen = camera > level * indent
        assert ((raster > level * indent) != seen).mean() < 0.02
        assert ((shifted > level * indent) != seen).mean() > 0.03  # 0.5 mm off is caught
    assert (camera > 0.75).mean() > 0.5  # the face was seen pressed


def test_the_integer_downsample_is_the_rounded_block_mean():
    """Block sums divided with numpy's rint (half to even), as the float mean rounds them."""
    from insertctl.scene.tactile import downsample

    rng = np.random.default_rng(0)
    for k in (2, 3, 4):
        for image in (
            rng.integers(0, 256, size=(60 * k, 40 * k, 3), dtype=np.uint8),
            np.tile(np.array([[0, 1], [1, 0]], np.uint8)[..., None] * 255, (30 * k, 20 * k, 3)),
        ):
            h, w, _ = image.shape
            mean = image.reshape(h // k, k, w // k, k, 3).mean(axis=(1, 3), dtype=np.float32)
            assert np.array_equal(downsample(image, k), np.rint(mean).astype(np.uint8))
