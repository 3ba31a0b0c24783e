"""The bench loads, the hand opens and closes with the motor, a scripted grasp lifts the object."""
import numpy as np

from myotact.bench.scripted import grasp_and_lift, hold
from myotact.devices.base import Device
from myotact.devices.bench import BenchDevice
from myotact.signals import CommandFrame


def test_reset_object_in_start_bin(bench, assert_healthy):
    tr = bench.truth()
    g = bench.geometry
    assert np.linalg.norm(tr.object_pos[:2] - g.start_bin_centre[:2]) < 0.006
    assert abs(tr.object_pos[2] - g.object_start_pos[2]) < 0.001
    # the plate is tared: it carries only the object's weight
    assert abs(tr.plate_force_n - bench.config.bench.object_mass_kg * 9.81) < 0.02
    # the four load cells share it by the lever rule: the start bin is at -x, near cells 1 and 4
    cells = tr.load_cells_n
    assert abs(cells.sum() - tr.plate_force_n) < 1e-9
    m = bench.model
    xy = np.array([m.geom(f"load_cell_{i}").pos[:2] for i in range(1, 5)])
    ox, oy = tr.object_pos[:2]
    expected = tr.plate_force_n * (0.25 + ox * xy[:, 0] / (4 * 0.15 ** 2)
                                   + oy * xy[:, 1] / (4 * 0.08 ** 2))
    np.testing.assert_allclose(cells, expected, atol=0.005)
    assert cells[0] > 3 * cells[1]
    assert abs(tr.aperture_m - g.open_aperture_m) < 0.005
    assert bench.sensor_volts()[1] == 0.0
    assert_healthy(bench)


def test_motor_closes_and_opens_hand(bench, assert_healthy):
    a0 = bench.aperture()
    hold(bench, 0.1, motor=1.0)
    a1 = bench.aperture()
    assert a1 < a0 - 0.02
    hold(bench, 0.03, motor=0.0)                  # coasts to the set-point (lag ~3 mm)
    a2 = bench.aperture()
    hold(bench, 0.2, motor=0.0)
    assert abs(bench.aperture() - a2) < 0.0005    # then holds at zero command
    hold(bench, 0.1, motor=-1.0)
    assert bench.aperture() > a1 + 0.02
    assert_healthy(bench)


def test_scripted_grasp_lifts_cylinder(bench, assert_healthy):
    grasp_and_lift(bench, close_motor=0.6, close_s=0.4, lift_m=0.08)
    tr = bench.truth()
    g = bench.geometry
    assert tr.object_pos[2] > g.object_start_pos[2] + 0.06
    assert tr.plate_force_n < 0.05                # off the plate
    p, c = bench.sensor_volts()
    assert p > 1.0 and c > bench.config.contact.threshold_v
    assert_healthy(bench)


def test_bench_device_is_a_device(bench):
    dev = BenchDevice(bench, lambda t: (0.001, 0.0))
    assert isinstance(dev, Device)
    t0 = bench.time
    f = dev.read()
    assert f.emg_flexor == 0.001 and f.t == t0
    dev.write(CommandFrame(t=f.t, motor=1.0))
    assert abs(bench.time - t0 - 0.001) < 1e-12
    dev.close()
