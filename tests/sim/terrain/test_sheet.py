"""A loose sheet's in-plane mechanics against Coulomb friction and a plane-stress membrane."""

import mujoco
import numpy as np
import pytest

from sim.terrain.ground import DeformableGround, Soil, SoilGrid
from sim.terrain.sheet import Sheet, SheetMechanics

MU_SF, ET_N_M, STICK_M = 0.35, 1500.0, 5e-4  # sheet-on-floor friction, membrane E t, stick range
GRIP = Soil(bekker_kphi=2.0e7, bekker_kc=0.0, bekker_n=1.0, elastic_k_pa_m=2.0e8, damping_pa_s_m=0.0,
            cohesion_pa=0.0, friction_deg=35.0, janosi_m=0.002)  # the foot grips the sheet better than the floor does
THICK_M, RADIUS_M, HALF_M = 0.005, 0.04, 0.01


def _mechanics(density_kg_m2: float = 1e-4) -> SheetMechanics:
    return SheetMechanics(membrane_n_m=ET_N_M, floor_friction=MU_SF, areal_density_kg_m2=density_kg_m2, stick_m=STICK_M)


class Strip:
    """A sheet strip along x (``length_m`` x ``width_m``) relaxed on its own
    (:meth:`Sheet.relax`): per node a normal load and a force, the field relaxed to rest."""

    def __init__(self, length_m: float = 0.8, width_m: float = 0.16, cell_m: float = 0.02) -> None:
        self.sheet = Sheet((0.0, length_m), (0.0, width_m), cell_m, _mechanics())
        self.load, self.force = self.sheet.load_n, self.sheet.force_n  # views: set them, then relax

    def column(self, i: int) -> np.ndarray:
        return np.arange(self.sheet.ny) * self.sheet.nx + i

    def pull(self, i: int, total_n: float) -> None:
        """A line force along +x on column ``i``, trapezoidal over the width (half at the edges)."""
        weights = np.ones(self.sheet.ny)
        weights[[0, -1]] = 0.5
        self.force[self.column(i), 0] = total_n * weights / weights.sum()

    def relax(self, passes: int = 6000) -> None:
        for p in range(passes):
            self.sheet.relax(backward=p % 2 == 1)
            if self.sheet.moved_m < 1e-12:
                break

    def end_stretch_m(self) -> float:
        return float(self.sheet.u_m[self.column(self.sheet.nx - 1), 0].mean())


def test_a_strip_below_its_floor_friction_stretches_as_a_plane_stress_membrane():
    """Held at one end (a heavy load there), pulled at the other by less than the floor could
    hold: the strip stretches by F L / (E t w), the uniaxial stretch of the membrane."""
    strip = Strip()
    strip.load[strip.column(0)] = 1e4  # clamped by friction
    force_n = 2.0
    strip.pull(strip.sheet.nx - 1, force_n)
    strip.relax()
    expected = force_n * 0.8 / (ET_N_M * 0.16)
    assert strip.end_stretch_m() == pytest.approx(expected, rel=0.05)
    assert strip.sheet.work_j < 1e-3 * force_n * expected  # only the sheet's own light weight slid
    assert np.abs(strip.sheet.u_m[strip.column(0)]).max() < STICK_M  # the held end stuck


def test_a_stretched_strip_springs_back_as_far_as_the_floor_friction_lets_it():
    """The free end carries a load N; pulled past mu N it slides out, stretching the strip.
    Let go, the membrane pulls it back until the floor holds: F = mu N, i.e. at the
    stretch mu N L / (E t w) (within the stick range)."""
    strip = Strip()
    end = strip.column(strip.sheet.nx - 1)
    strip.load[strip.column(0)] = 1e4
    load_n = 5.0
    strip.load[end] = load_n / len(end)
    strip.pull(strip.sheet.nx - 1, 2.0 * MU_SF * load_n + 3.0)  # well past what the end's floor holds
    strip.relax()
    pulled = strip.end_stretch_m()
    assert pulled > 2 * MU_SF * load_n * 0.8 / (ET_N_M * 0.16)
    strip.force[:] = 0.0
    strip.relax()
    held = MU_SF * load_n * 0.8 / (ET_N_M * 0.16)
    assert strip.end_stretch_m() == pytest.approx(held, rel=0.05, abs=STICK_M)
    assert 0.0 < strip.end_stretch_m() < pulled


def _plate_on_a_sheet(density_kg_m2: float = 1e-4):
    """A mocap plate over a 0.3 m square loose sheet, 5 mm thick, on a rigid floor."""
    model = mujoco.MjModel.from_xml_string(f"""
<mujoco><option timestep="0.002"/><worldbody>
  <body name="plate" mocap="true" pos="0 0 {THICK_M + HALF_M}">
    <geom name="plate" type="cylinder" size="{RADIUS_M} {HALF_M}" contype="0" conaffinity="0"/>
  </body></worldbody></mujoco>""")
    sheet = Sheet((-0.15, 0.15), (-0.15, 0.15), 0.04, _mechanics(density_kg_m2))
    grid = SoilGrid((-0.15, 0.15), (-0.15, 0.15), 0.004, lambda x, y: np.full_like(x, THICK_M),
                    lambda x, y: np.zeros_like(x), GRIP, sheet_m=THICK_M, sheet=sheet)
    return model, mujoco.MjData(model), DeformableGround([grid], model, ["plate"]), sheet


def _move(model, data, ground, x_m, z_m):
    data.mocap_pos[0] = [x_m, 0.0, z_m]
    mujoco.mj_kinematics(model, data)
    ground.apply(data, model.opt.timestep)


def test_a_plate_pulled_across_a_sheet_drags_it_only_past_mu_sf_times_its_load():
    model, data, ground, sheet = _plate_on_a_sheet()
    z = THICK_M + HALF_M - 0.002  # 2 mm into the sheet
    for step in range(50):
        _move(model, data, ground, 0.0, THICK_M + HALF_M - 0.002 * step / 49)
    load = ground.force_n[0, 2]
    holds = MU_SF * load
    forces, sheet_x = [], []
    for x in np.linspace(0.0, 0.03, 3000):  # 3 cm at 5 mm/s
        _move(model, data, ground, x, z)
        forces.append(-ground.force_n[0, 0])
        sheet_x.append(sheet.displacement_at(x, 0.0)[0])
    forces, sheet_x = np.array(forces), np.array(sheet_x)
    below = forces < 0.95 * holds
    assert below.any() and np.all(sheet_x[below] < STICK_M + 1e-6)  # below mu_sf N the sheet sticks
    assert forces[-500:].mean() == pytest.approx(holds, rel=0.05)  # then it drags at mu_sf N
    assert sheet_x[-1] > 0.02  # and the sheet travels with the plate
    assert ground.slip_m[0] == 0.0  # the plate never slipped on the sheet: its grip is higher
    assert ground.sheet_work_j == pytest.approx(holds * (sheet_x[-1] - sheet_x[below].max()), rel=0.05)


def test_a_pinned_sheet_holds_the_plate_by_its_grip_alone():
    model, data, ground, sheet = _plate_on_a_sheet()
    pinned = DeformableGround(ground.grids, model, ["plate"], sheets=False)
    z = THICK_M + HALF_M - 0.002
    for step in range(50):
        _move(model, data, pinned, 0.0, THICK_M + HALF_M - 0.002 * step / 49)
    for x in np.linspace(0.0, 0.03, 300):
        _move(model, data, pinned, x, z)
    grip = np.tan(np.deg2rad(GRIP.friction_deg)) * pinned.force_n[0, 2]
    assert -pinned.force_n[0, 0] == pytest.approx(grip * (1 - np.exp(-4)), rel=0.02)
    assert pinned.slip_m[0] > 0.02 and np.all(sheet.u_m == 0.0)
