"""The deformable ground against Bekker-Wong, Janosi-Hanamoto and its own energy balance."""

import mujoco
import numpy as np
import pytest

from sim.episode import Walk, WalkConfig
from sim.terrain.ground import DeformableGround, Soil, SoilGrid, show_soil

SOIL = Soil(bekker_kphi=2.0e7, bekker_kc=2.0e4, bekker_n=1.1, elastic_k_pa_m=2.0e8, damping_pa_s_m=0.0,
            cohesion_pa=500.0, friction_deg=30.0, janosi_m=0.005)
RADIUS_M, HALF_M, DEPTH_M = 0.04, 0.01, 0.05  # plate radius, half thickness; soil depth


def _plate_model(free: bool, mass_kg: float = 20.0) -> mujoco.MjModel:
    # overdamped, so the load comes on quasi-statically (a drop would overshoot the yield)
    joint = '<joint name="z" type="slide" axis="0 0 1" damping="5000"/>' if free else ""
    body = "body" if free else 'body mocap="true"'
    return mujoco.MjModel.from_xml_string(f"""
<mujoco><option timestep="0.001"/><worldbody>
  <{body} name="plate" pos="0 0 {DEPTH_M + HALF_M}">{joint}
    <geom name="plate" type="cylinder" size="{RADIUS_M} {HALF_M}" mass="{mass_kg}" contype="0" conaffinity="0"/>
  </body></worldbody></mujoco>""")


def _grid(soil: Soil = SOIL, sheet_m: float | None = None) -> SoilGrid:
    return SoilGrid((-0.1, 0.1), (-0.1, 0.1), 0.002, lambda x, y: np.full_like(x, DEPTH_M),
                    lambda x, y: np.zeros_like(x), soil, sheet_m=sheet_m)


def _settle(model, data, ground, seconds):
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step1(model, data)
        ground.apply(data, model.opt.timestep)
        mujoco.mj_step2(model, data)


def _bekker_depth(load_n: float) -> float:
    area = np.pi * RADIUS_M ** 2
    return (load_n / area / (SOIL.bekker_kc / RADIUS_M + SOIL.bekker_kphi)) ** (1 / SOIL.bekker_n)


def test_plate_under_static_load_sinks_to_the_bekker_depth_and_keeps_its_plastic_print():
    model = _plate_model(free=True)
    data = mujoco.MjData(model)
    grid = _grid()
    ground = DeformableGround([grid], model, ["plate"])
    _settle(model, data, ground, 2.0)
    sinkage = -data.qpos[0]
    expected = _bekker_depth(20.0 * 9.81)
    assert sinkage == pytest.approx(expected, rel=0.05)
    data.qpos[0] += 0.02  # lift it off: the elastic part springs back, the plastic part stays
    mujoco.mj_forward(model, data)
    model.body_mass[1] = 1e-6
    model.opt.gravity[2] = 0.0
    _settle(model, data, ground, 0.05)
    pressure = SOIL.pressure_pa(expected, RADIUS_M)
    print_m = grid.plastic_m[50, 50]
    assert print_m == pytest.approx(expected - pressure / SOIL.elastic_k_pa_m, rel=0.05)
    assert 0 < print_m < expected and grid.plastic_m[0, 0] == 0.0


def test_a_loose_sheet_gives_way_over_its_void_then_carries_as_bekker_and_keeps_the_print():
    """A sheet 10 mm thick lying 40 mm above its base (spanning a hollow): the plate goes
    through the air freely, then sinks into the sheet on the base to the Bekker depth."""
    sheet_m = 0.01
    void_m = DEPTH_M - sheet_m
    model = _plate_model(free=True)
    data = mujoco.MjData(model)
    grid = _grid(sheet_m=sheet_m)
    assert grid.void_m[50, 50] == pytest.approx(void_m)
    ground = DeformableGround([grid], model, ["plate"])
    _settle(model, data, ground, 3.0)
    expected = _bekker_depth(20.0 * 9.81)
    assert -data.qpos[0] == pytest.approx(void_m + expected, abs=0.05 * expected)
    pressure = SOIL.pressure_pa(expected, RADIUS_M)
    assert grid.plastic_m[50, 50] == pytest.approx(void_m + expected - pressure / SOIL.elastic_k_pa_m, abs=0.05 * expected)


def _mocap():
    model = _plate_model(free=False)
    data = mujoco.MjData(model)
    ground = DeformableGround([_grid()], model, ["plate"])
    return model, data, ground


def _move(model, data, ground, x_m, z_m):
    data.mocap_pos[0] = [x_m, 0.0, z_m]
    mujoco.mj_kinematics(model, data)
    ground.apply(data, 0.001)


def test_shear_force_follows_janosi_hanamoto():
    model, data, ground = _mocap()
    z = DEPTH_M + HALF_M - 0.004  # 4 mm into the soil
    for step in range(20):  # press in slowly
        _move(model, data, ground, 0.0, DEPTH_M + HALF_M - 0.004 * step / 19)
    normal = ground.force_n[0, 2]
    strength = SOIL.cohesion_pa * np.pi * RADIUS_M ** 2 + normal * np.tan(np.deg2rad(SOIL.friction_deg))
    for j in np.linspace(0.0005, 0.04, 40):  # drag along +x
        _move(model, data, ground, j, z)
        expected = -strength * (1 - np.exp(-j / SOIL.janosi_m))
        assert ground.force_n[0, 0] == pytest.approx(expected, rel=0.05, abs=0.02)
    assert ground.slip_m[0] > 0.01  # past 4 K the foot slipped


def test_load_unload_cycle_dissipates_its_hysteresis_area():
    model, data, ground = _mocap()
    top, depth = DEPTH_M + HALF_M, 0.006
    path = np.concatenate([np.linspace(0, depth, 3000), np.linspace(depth, 0, 3000)])
    for s in path:
        _move(model, data, ground, 0.0, top - s)
    b = RADIUS_M
    k = SOIL.bekker_kc / b + SOIL.bekker_kphi
    p_max = k * depth ** SOIL.bekker_n
    area = np.pi * RADIUS_M ** 2
    loading = area * k * depth ** (SOIL.bekker_n + 1) / (SOIL.bekker_n + 1)
    elastic = area * p_max ** 2 / (2 * SOIL.elastic_k_pa_m)
    assert ground.work_j == pytest.approx(loading - elastic, rel=0.05)
    assert ground.force_n[0, 2] == 0.0  # off the soil again


def test_feet_off_the_soft_patch_feel_nothing():
    """Standing on the flat start pad of a grass course: the same as with no soil at all."""
    runs = []
    for soil in (True, False):
        w = Walk(WalkConfig(terrain="grass", distance_m=1.0, deformable_ground=soil))
        w.plant.advance(w.robot.home_joint_angles_rad, 500)
        runs.append((w.robot.data.qpos.copy(), np.array(w.plant.power.log.current_a)))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


def test_same_seed_same_footprints_poses_and_power():
    runs = []
    for _ in range(2):
        w = Walk(WalkConfig(terrain="black", distance_m=1.0, seed=3))
        w.robot.reset_home(xy_m=(0.5, 0.0))
        for _ in range(40):
            w.plant.advance(w.gait.step(w.plant.sense(w.robot.torso_position_m[:2], 0.0), 0.02), 10)
        runs.append((w.ground.grids[0].plastic_m.copy(), w.robot.data.qpos.copy(), np.array(w.plant.power.log.current_a)))
    assert runs[0][0].max() > 0.001  # prints were made
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("terrain", ["grass", "black", "grass_rough", "black_rough"])
def test_twenty_seconds_of_random_commands_on_soft_ground(terrain):
    w = Walk(WalkConfig(terrain=terrain, distance_m=1.0))
    w.robot.reset_home(xy_m=(1.0, 0.0))
    w.robot.data.qpos[2] += 0.06
    rng = np.random.default_rng(1)
    lo, hi = w.robot.model.jnt_range[1:].T
    for _ in range(200):  # a new random goal every 0.1 s
        w.plant.advance(rng.uniform(lo, hi), 50)
    assert w.robot.warnings() == {}
    assert np.all(np.isfinite(w.robot.data.qpos)) and np.isfinite(w.ground.work_j)
    assert w.ground.work_j > 0  # soft ground takes energy, never gives it


def test_height_fields_show_the_footprints():
    model = _plate_model(free=False)
    data = mujoco.MjData(model)
    grid = _grid()
    ground = DeformableGround([grid], model, ["plate"])
    for s in np.linspace(0, 0.005, 50):
        _move(model, data, ground, 0.0, DEPTH_M + HALF_M - s)
    assert grid.trodden and grid.surface_m[50, 50] < DEPTH_M - 0.001
    assert show_soil(model, [grid]) == []  # this grid has no height field to write


def test_a_depth_frame_over_trodden_fabric_shows_the_print():
    from sim.sensors import RGBDCamera, XtionSpec
    from sim.terrain import Course, build_arena

    spec, _, grids = build_arena(Course.single("black", 3.0), 0)
    spec.worldbody.add_camera(name="down", pos=[1.0, 0.0, 1.0], xyaxes=[1, 0, 0, 0, 1, 0])
    spec.worldbody.add_camera(name="away", pos=[1.5, 0.0, 0.2], xyaxes=[0, -1, 0, 0, 0, 1])  # looks along +x
    stamp = spec.worldbody.add_body(name="stamp", mocap=True, pos=[1.0, 0.0, 0.5])
    stamp.add_geom(name="stamp", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0], contype=0, conaffinity=0,
                   group=3)
    model = spec.compile()
    data = mujoco.MjData(model)
    show_soil(model, grids)
    grid = next(g for g in grids if g.x_m[0] <= 1.0 <= g.x_m[1])
    ground = DeformableGround([grid], model, ["stamp"])
    top = grid.z0_m[grid.ny // 2, round((1.0 - grid.x_m[0]) / grid.dx)]
    with RGBDCamera(model, "down", XtionSpec(width_px=160, height_px=120), noise=False) as camera:
        mujoco.mj_forward(model, data)
        _, before = camera.capture(data, None)
        for z in np.linspace(top + 0.012, top + 0.012 - 0.004, 40):  # press the stamp 4 mm in, lift it off
            data.mocap_pos[0] = [1.0, 0.0, z]
            mujoco.mj_kinematics(model, data)
            ground.apply(data, 0.002)
        data.mocap_pos[0] = [1.0, 0.0, 0.5]
        mujoco.mj_forward(model, data)
        moved = grid.unshown_points()
        assert len(moved) and camera.may_see(data, moved)
        with RGBDCamera(model, "away", XtionSpec(width_px=160, height_px=120)) as away:
            assert not away.may_see(data, moved)  # the print lies behind it: no re-upload needed
        camera.upload_hfields(show_soil(model, [g for g in grids if g.trodden]))
        assert len(grid.unshown_points()) == 0
        _, after = camera.capture(data, None)
    deeper = after - before
    assert deeper[60, 80] > 0.001  # the print's centre, in the image centre
    assert abs(deeper[5, 5]) < 1e-4 and grid.plastic_m.max() > 0.001
