import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import sim  # noqa: F401  headless GL
from sim.sensors import DriftingLocalization, DriftSpec, RGBDCamera, XtionSpec, camera_pose, depth_noise

SMALL = XtionSpec(width_px=160, height_px=120)


def _wall_scene(distance_m: float, with_box: bool = False) -> mujoco.MjModel:
    box = '<geom type="box" pos="0 0.05 1.5" size="0.1 0.1 0.1" rgba="1 0 0 1"/>' if with_box else ""
    return mujoco.MjModel.from_xml_string(f"""<mujoco><worldbody>
      <light pos="0 0 0" dir="0 0 1" directional="true"/>
      <camera name="cam" pos="0 0 0" xyaxes="1 0 0 0 -1 0"/>
      <geom type="box" pos="0 0 {distance_m}" size="5 5 0.01" rgba="0.5 0.5 0.5 1"/>{box}
    </worldbody></mujoco>""")


def test_focal_length_is_the_xtions():
    assert XtionSpec().focal_px == pytest.approx(579.4, abs=2.0)


def test_plane_depth_without_noise_is_exact_within_1_percent():
    model = _wall_scene(2.0 + 0.01)  # wall face at 2.0 m
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with RGBDCamera(model, "cam", SMALL, noise=False) as cam:
        _, depth = cam.capture(data, None)
    assert np.all(depth > 0)
    assert np.abs(depth - 2.0).max() < 0.02


def test_depth_noise_std_at_2_m_is_5_7_mm():
    depth = depth_noise(np.full((480, 640), 2.0), XtionSpec(), np.random.default_rng(0))
    assert depth.std() == pytest.approx(0.0057, rel=0.3)
    assert depth.mean() == pytest.approx(2.0, abs=0.002)


def test_out_of_range_depth_is_no_data():
    spec = XtionSpec()
    depth = depth_noise(np.array([[0.5, 1.0, 3.0, 4.0]]), spec, np.random.default_rng(0))
    assert depth[0, 0] == 0 and depth[0, 3] == 0 and depth[0, 1] > 0 and depth[0, 2] > 0


def test_colour_and_depth_are_registered():
    model = _wall_scene(2.5, with_box=True)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with RGBDCamera(model, "cam", SMALL, noise=False) as cam:
        rgb, depth = cam.capture(data, None)
    red = rgb[..., 0].astype(int) - rgb[..., 1] > 80
    near = (depth > 0) & (depth < 2.0)
    assert red.sum() > 100
    assert (red ^ near).sum() <= 0.02 * red.sum()  # same pixels, edges included


def test_camera_pose_is_the_optical_frame():
    model = _wall_scene(2.0)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    _, q = camera_pose(model, data, "cam")
    # this MuJoCo camera looks along +z with image-down = +y: optical frame == world
    assert np.allclose(Rotation.from_quat(q).as_matrix(), np.eye(3), atol=1e-9)


def test_localization_drifts_with_distance_and_zero_spec_is_ground_truth():
    rng = np.random.default_rng(0)
    exact = DriftingLocalization(DriftSpec(0.0, 0.0, 0.0), rng)
    drifting = DriftingLocalization(DriftSpec(), np.random.default_rng(1))
    q = np.array([0.0, 0.0, 0.0, 1.0])
    errors = []
    for x in np.linspace(0, 3, 301):
        p = np.array([x, 0.0, 0.1])
        assert np.allclose(exact.estimate(p, q)[0], p)
        errors.append(np.linalg.norm(drifting.estimate(p, q)[0] - p))
    assert 0 < np.mean(errors[:30]) < np.mean(errors[-30:]) < 0.2


@pytest.mark.parametrize("terrain", ["flat", "blocks", "grass_rough"])
def test_one_pass_gives_the_two_pass_images_bit_for_bit(terrain):
    from sim.episode import Walk, WalkConfig

    walk = Walk(WalkConfig(terrain=terrain, distance_m=0.2))
    with RGBDCamera(walk.robot.model, "rgbd", SMALL) as cam:
        assert cam._opaque
        for step, _ in enumerate(walk):
            if step % 100:
                continue
            cam._renderer.update_scene(walk.robot.data, camera="rgbd")
            (rgb_1, depth_1), (rgb_2, depth_2) = cam._one_pass(), cam._colour_then_depth_pass()
            assert np.array_equal(rgb_1, rgb_2)
            near = depth_2 < 50.0  # beyond, the sky's depth differs between passes, and is no data
            assert np.array_equal(depth_1[near], depth_2[near]) and np.all(depth_1[~near] > 50.0)
            rng = np.random.default_rng(step)
            assert np.array_equal(depth_noise(depth_1, cam.spec, np.random.default_rng(step)),
                                  depth_noise(depth_2, cam.spec, rng))


def test_a_translucent_fabric_gets_its_own_depth_pass():
    from sim.episode import Walk, WalkConfig

    with RGBDCamera(Walk(WalkConfig(terrain="black")).robot.model, "rgbd", SMALL) as cam:
        assert not cam._opaque  # a colour pass would write no depth for the fabric, the sensor sees
