import cv2
import numpy as np
import pytest

from cotbench.perception.features import FEATURES, FeatureContext, GroundFrame, extract, feature_set
from cotbench.perception.features.image import wavelet_energy_maps

RNG = np.random.default_rng(0)
FLAT = GroundFrame.from_normal(np.zeros(3), [0, 0, 1])


def _plane(n=40000, slope_deg=0.0, half=1.0):
    xy = RNG.uniform(-half, half, (n, 2))
    z = np.tan(np.deg2rad(slope_deg)) * xy[:, 0]
    return np.column_stack([xy, z])


def _ctx(points, colours=None, **kw):
    colours = np.tile([0.5, 0.5, 0.5], (len(points), 1)) if colours is None else colours
    return FeatureContext(points, colours, np.random.default_rng(1), ground=kw.pop("ground", FLAT), **kw)


CENTRE = np.zeros((1, 3))


def test_orientation_of_a_horizontal_plane_is_up_and_of_a_30_deg_slope_is_30_deg():
    assert extract("Ori", _ctx(_plane()), CENTRE)[0] == pytest.approx([0, 0, 1], abs=0.02)
    normal = extract("Ori", _ctx(_plane(slope_deg=30.0)), CENTRE)[0]
    assert np.degrees(np.arccos(normal[2])) == pytest.approx(30.0, abs=1.5)


def test_shape_of_plane_line_and_blob():
    plane = extract("Shape", _ctx(_plane()), CENTRE)[0]
    line = extract("Shape", _ctx(np.column_stack([RNG.uniform(-1, 1, 5000), 1e-4 * RNG.standard_normal((5000, 2))])),
                   CENTRE)[0]
    blob = extract("Shape", _ctx(RNG.normal(0, 0.1, (20000, 3))), CENTRE)[0]
    assert plane[1] > 0.85 and plane[2] < 0.01  # planar, no scatter
    assert line[0] > 0.95  # linear
    assert blob[2] > 0.8 and blob[3] == pytest.approx(1 / 3, abs=0.05)  # isotropic


def test_height_of_a_step():
    low = _plane(20000)
    high = _plane(20000) + [0.0, 0.0, 0.05]
    step = np.vstack([low[low[:, 0] < 0], high[high[:, 0] >= 0]])
    h = extract("Height", _ctx(step), np.array([[0.1, 0.0, 0.05], [-0.5, 0.0, 0.0]]))
    assert h[0, 0] == pytest.approx(0.05) and h[0, 3] == pytest.approx(0.05, abs=0.002)  # point height, range
    assert h[1, 3] == pytest.approx(0.0, abs=1e-9) and h[1, 2] < 1e-6  # far from the step: level


def test_ground_plane_is_fitted_when_not_given():
    tilted = _plane(slope_deg=10.0) + [0, 0, 0.3]
    ctx = FeatureContext(tilted, np.zeros((len(tilted), 3)), np.random.default_rng(0))
    assert np.degrees(np.arccos(ctx.ground.axes[2, 2])) == pytest.approx(10.0, abs=0.5)
    assert extract("Ori", ctx, tilted[:1])[0] == pytest.approx([0, 0, 1], abs=0.03)


def test_lab_m_of_a_uniform_patch_is_opencvs_lab():
    colour = np.array([0.2, 0.6, 0.3])
    lab = extract("Lab-M", _ctx(_plane(), np.tile(colour, (40000, 1))), CENTRE)[0]
    expected = cv2.cvtColor(colour.astype(np.float32).reshape(1, 1, 3), cv2.COLOR_RGB2Lab).ravel()
    assert lab == pytest.approx(expected, abs=1e-3)
    assert extract("RGB-P", _ctx(_plane(), np.tile(colour, (40000, 1))), CENTRE)[0] == pytest.approx(colour)


def test_wave_energy_is_larger_for_a_fine_checkerboard_and_orders_stripes():
    y, x = np.mgrid[0:128, 0:128]
    checker = ((x // 2 + y // 2) % 2).astype(float)
    flat = np.full((128, 128), 0.5)
    vertical_stripes = ((x // 2) % 2).astype(float)  # intensity changes along x
    energy = lambda img: np.array([m[-1, -1] for m in wavelet_energy_maps(img)])  # noqa: E731
    assert energy(checker).sum() > 100 * energy(flat).sum() + 1e-9
    h, v, d = energy(vertical_stripes)
    assert v > 10 * h and v > 10 * d
    ctx = _ctx(_plane(), image=(np.dstack([vertical_stripes] * 3) * 255).astype(np.uint8),
               pixels=np.array([[64.0, 64.0]]))
    wave = extract("Wave", ctx, CENTRE)[0]
    assert wave[1] > 10 * wave[0]


def test_slic_features_of_a_two_colour_image_give_the_two_colours():
    img = np.zeros((120, 160, 3), np.uint8)
    img[:, :80] = (200, 30, 30)
    img[:, 80:] = (30, 30, 200)
    ctx = _ctx(_plane(), image=img, pixels=np.array([[20.0, 60.0], [140.0, 60.0]]))
    rgb = extract("RGB-S", ctx, np.zeros((2, 3)))
    assert rgb == pytest.approx(np.array([[200, 30, 30], [30, 30, 200]]) / 255.0, abs=1e-6)
    assert extract("ab-S", ctx, np.zeros((2, 3))).shape == (2, 2)


def _rendered_lab(terrain):
    from cotbench.perception.features.colour import to_lab
    from sim.episode import Walk, WalkConfig
    from sim.sensors import RGBDCamera

    walk = Walk(WalkConfig(terrain=terrain))
    with RGBDCamera(walk.robot.model, "rgbd") as camera:
        rgb = camera.capture(walk.robot.data, np.random.default_rng(0))[0].astype(np.float32) / 255.0
    return to_lab(rgb.reshape(-1, 3)).reshape(rgb.shape)


def _lab(img):
    from cotbench.perception.features.colour import to_lab

    rgb = img.astype(np.float32) / 255.0
    return to_lab(rgb.reshape(-1, 3)).reshape(rgb.shape)


def test_the_compiled_slic_gives_scikit_images_labels_label_for_label():
    from skimage.segmentation import slic as reference

    from cotbench.perception.features.image import SLIC_COMPACTNESS, SLIC_SEGMENTS
    from cotbench.perception.features.superpixels import slic

    noise = RNG.integers(0, 256, (240, 320, 3)).astype(np.uint8)
    stripes = np.repeat((np.arange(640) // 50 % 2 * 255).astype(np.uint8)[None, :, None], 480, 0).repeat(3, 2)
    images = {"blocks, rendered": _rendered_lab("blocks"), "black_rough, rendered": _rendered_lab("black_rough"),
              "noise": _lab(noise), "smooth": _lab(cv2.GaussianBlur(noise, (31, 31), 8)),
              "stripes (exact ties)": _lab(stripes), "uniform": _lab(np.full((60, 80, 3), 128, np.uint8)),
              "tiny": _lab(noise[:5, :7])}
    for name, lab in images.items():
        for segments, compactness in ((SLIC_SEGMENTS, SLIC_COMPACTNESS), (50, 3.0)):
            want = reference(lab, n_segments=segments, compactness=compactness, convert2lab=False, start_label=0,
                             channel_axis=-1)
            got = slic(lab, segments, compactness)
            assert got.dtype == want.dtype and np.array_equal(got, want), (name, segments, int((got != want).sum()))
    with pytest.raises(ValueError, match="non-finite"):
        slic(np.full((8, 8, 3), np.nan), 4, 10.0)


def test_degenerate_neighbourhoods_give_finite_documented_fallbacks():
    sparse = np.array([[0.0, 0.0, 0.0], [5.0, 5.0, 0.0]])
    out = extract("Set", _ctx(sparse), sparse[:1])
    assert np.isfinite(out).all()
    assert out[0, :4].tolist() == [0, 0, 0, 0] and out[0, -3:].tolist() == [0, 0, 1]


def test_registry_names_dimensions_and_errors():
    assert feature_set("Set").dim == 11 and feature_set("Lab-M Ori").dim == 6 and feature_set("RGB-M Shape").dim == 7
    assert feature_set("Wave").needs_image and not feature_set("Lab-M Ori").needs_image
    assert [f.name for f in feature_set("Lab-M Ori").features] == ["Lab-M", "Ori"]
    with pytest.raises(ValueError, match="Lab-M"):
        feature_set("Lab-X")
    with pytest.raises(ValueError, match="image"):
        extract("Lab-S", _ctx(_plane(1000)), CENTRE)
    assert set(FEATURES) >= {"RGB-S", "Lab-S", "ab-S", "Wave", "RGB-P", "Lab-P", "RGB-M", "Lab-M", "Height",
                             "Shape", "Ori", "Set"}


def test_a_context_over_a_subset_sees_what_a_context_over_the_gathered_subset_sees():
    rng = np.random.default_rng(2)
    points, colours = rng.uniform(-1, 1, (120_000, 3)) * [1, 1, 0.05], rng.uniform(0, 1, (120_000, 3))
    subset = np.sort(rng.choice(len(points), 70_000, replace=False))
    centres = points[subset[:30]]
    by_index = FeatureContext(points, colours, np.random.default_rng(5), ground=FLAT, subset=subset)
    gathered = FeatureContext(points[subset], colours[subset], np.random.default_rng(5), ground=FLAT)
    for name in ("Lab-M", "Set", "RGB-P"):
        assert np.array_equal(extract(name, by_index, centres), extract(name, gathered, centres))
