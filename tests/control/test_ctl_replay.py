"""`myotact replay` (SYSTEM.md §9): columns, identity with Controller.step, malformed CSV."""
import csv
import math

import numpy as np
import pytest
from click.testing import CliRunner

from myotact.cli import main
from myotact.config import Config
from myotact.control import Controller
from myotact.devices.replay import (EXAMPLE, ReplayData, ReplayDevice, ReplayError,
                                    example_signals, read_replay_csv, replay_arrays,
                                    write_input_csv)
from myotact.signals import REPLAY_OUTPUT_COLUMNS, SensorFrame


def invoke(*args):
    return CliRunner().invoke(main, ["replay", *map(str, args)])


@pytest.mark.parametrize("condition", ["standard", "tactile"])
def test_cli_on_the_bundled_example(tmp_path, condition):
    out = tmp_path / "out.csv"
    r = invoke(EXAMPLE, "-o", out, "--condition", condition)
    assert r.exit_code == 0, r.output
    with open(out) as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == REPLAY_OUTPUT_COLUMNS
    n_in = sum(1 for _ in open(EXAMPLE)) - 1
    assert len(rows) - 1 == n_in
    sides = {r[6] for r in rows[1:]}
    assert sides <= {"none", "palmar", "dorsal"} and "palmar" in sides
    fast = [int(r[11]) for r in rows[1:]]
    assert sum(fast) >= 1                     # the example contains a fast slip
    tactor = [float(r[8]) for r in rows[1:]]
    assert (max(tactor) > 0) == (condition == "tactile")


def test_replay_equals_controller_step_on_raw_frames(tmp_path):
    """Block-wise envelope + per-tick rest == Controller.step with the per-tick envelope,
    NaN samples included."""
    data = example_signals(duration_s=3.0, seed=3)
    ef = data.emg_flexor.copy()
    ef[[100, 1500, 1501]] = np.nan
    p = data.pressure.copy()
    p[2000] = np.nan
    data = ReplayData(data.t, ef, data.emg_extensor, p, data.contact_raw)
    cfg = Config.default()
    for condition in ("standard", "tactile"):
        got = replay_arrays(data, cfg, condition)
        ctrl = Controller(cfg, condition)
        ref = [ctrl.step(SensorFrame(*r)) for r in zip(
            data.t.tolist(), ef.tolist(), data.emg_extensor.tolist(), p.tolist(),
            data.contact_raw.tolist())]
        cols = [c for c in REPLAY_OUTPUT_COLUMNS] + ["fault"]
        for a, b in zip(got, ref):
            assert all(getattr(a, c) == getattr(b, c) for c in cols)
        assert sum(f.fault for f in got) == 4


def test_output_values_round_trip(tmp_path):
    out = tmp_path / "o.csv"
    assert invoke(EXAMPLE, "-o", out, "--condition", "tactile").exit_code == 0
    data = read_replay_csv(EXAMPLE)
    ref = replay_arrays(data, Config.default(), "tactile")
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    for r, c in zip(rows[::97], ref[::97]):
        assert float(r["u_close"]) == c.u_close and float(r["tactor_hz"]) == c.tactor_hz
        assert r["contact_side"] == ["none", "palmar", "dorsal"][c.contact_side]


def write(tmp_path, text, name="in.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


HEAD = "t,emg_flexor,emg_extensor,pressure,contact_raw\n"


@pytest.mark.parametrize("body, needles", [
    ("t,emg_flexor,emg_extensor,contact_raw\n0,0,0,0\n", ["line 1", "'pressure'"]),
    (HEAD + "0.000,0,0,0,0\n0.001,0,abc,0,0\n", ["line 3", "'emg_extensor'", "'abc'"]),
    (HEAD + "0.000,0,0,0,0\n0.001,0,0,0,0\n0.001,0,0,0,0\n", ["line 4", "'t'", "increasing"]),
    (HEAD + "0.000,0,0,0,0\n0.002,0,0,0,0\n", ["line 3", "'t'", "0.001 s"]),
    (HEAD + "0.000,0,0,0,0\n0.001,0,0,0\n", ["line 3", "4 cells", "expected 5"]),
    (HEAD + "0.000,0,0,0,0\nnan,0,0,0,0\n", ["line 3", "'t'", "finite"]),
    (HEAD, ["no data rows"]),
    ("", ["empty file"]),
])
def test_malformed_input_names_line_and_column(tmp_path, body, needles):
    p = write(tmp_path, body)
    r = invoke(p, "-o", tmp_path / "o.csv", "--condition", "standard")
    assert r.exit_code != 0
    for s in needles:
        assert s in r.output, r.output
    assert str(p) in r.output


def test_envelope_columns_need_envelope_off(tmp_path):
    p = write(tmp_path, "t,env_flexor,env_extensor,pressure,contact_raw\n0,0.1,0,0,0\n"
              "0.001,0.2,0,0,0\n")
    r = invoke(p, "-o", tmp_path / "o.csv", "--condition", "standard")
    assert r.exit_code != 0 and "emg.envelope = false" in r.output
    cfg = write(tmp_path, "[emg]\nenvelope = false\n[calibration]\nupper_flexor = 0.4\n",
                "c.toml")
    r = invoke(p, "-o", tmp_path / "o.csv", "--condition", "standard", "--config", cfg)
    assert r.exit_code == 0, r.output
    rows = list(csv.DictReader(open(tmp_path / "o.csv")))
    assert float(rows[1]["s_flexor"]) == pytest.approx(0.5)     # 0.2 / 0.4


def test_bad_config_is_a_clean_error(tmp_path):
    cfg = write(tmp_path, "[reflex]\np_grasp_v = -1\n", "c.toml")
    r = invoke(EXAMPLE, "-o", tmp_path / "o.csv", "--condition", "tactile", "--config", cfg)
    assert r.exit_code != 0 and "p_grasp_v" in r.output and "-1" in r.output


def test_missing_cells_are_missing_samples(tmp_path):
    p = write(tmp_path, HEAD + "0.000,0,0,0,0\n0.001,,0,nan,0\n0.002,0,0,0,0\n")
    d = read_replay_csv(p)
    assert math.isnan(d.emg_flexor[1]) and math.isnan(d.pressure[1])
    r = invoke(p, "-o", tmp_path / "o.csv", "--condition", "tactile")
    assert r.exit_code == 0 and "1 fault ticks" in r.output


def test_replay_device_protocol(tmp_path):
    from myotact.devices.base import Device
    data = example_signals(duration_s=0.05)
    p = tmp_path / "x.csv"
    write_input_csv(p, data)
    dev = ReplayDevice.from_csv(p)
    assert isinstance(dev, Device) and dev.realtime is False
    ctrl = Controller(Config.default(), "tactile")
    while not dev.exhausted:
        dev.write(ctrl.step(dev.read()))
    assert len(dev.commands) == 50
    with pytest.raises(StopIteration):
        dev.read()


def test_read_error_type():
    with pytest.raises(ReplayError, match="cannot open"):
        read_replay_csv("/nonexistent/x.csv")


def test_utf8_bom_and_spaces_are_accepted(tmp_path):
    p = tmp_path / "bom.csv"
    p.write_bytes(("\ufeff" + "t, emg_flexor, emg_extensor, pressure, contact_raw\n"
                   "0.000, 0.1, 0.0, 0.0, 0.0\n0.001, 0.1, 0.0, 0.0, 0.0\n").encode("utf-8"))
    d = read_replay_csv(p)
    assert len(d) == 2 and d.emg_flexor[1] == 0.1
