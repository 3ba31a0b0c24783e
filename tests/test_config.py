import pytest

from myotact.config import Config, ConfigError


def test_default_round_trips_through_toml():
    cfg = Config.default()
    assert Config.from_toml(cfg.to_toml()) == cfg
    assert Config.from_toml(cfg.to_toml(comments=False)) == cfg


def test_out_of_range_names_key_value_and_range():
    with pytest.raises(ConfigError) as exc:
        Config.from_toml("[contact]\ns_tip = 1.5\n", source="lab.toml")
    msg = str(exc.value)
    assert "lab.toml" in msg and "s_tip" in msg and "1.5" in msg and "(0.0, 1.0)" in msg


def test_unknown_key_and_section_are_errors():
    with pytest.raises(ConfigError, match="unknown key .reflex. kk"):
        Config.from_toml("[reflex]\nkk = 1\n")
    with pytest.raises(ConfigError, match="unknown section"):
        Config.from_toml("[nope]\na = 1\n")


def test_wrong_type_is_an_error():
    with pytest.raises(ConfigError, match="expected a number"):
        Config.from_toml('[emg]\nlowpass_hz = "five"\n')


def test_replace_validates_and_keeps_original():
    cfg = Config.default()
    cfg2 = cfg.replace(reflex={"k_per_v": 2.5})
    assert cfg2.reflex.k_per_v == 2.5 and cfg.reflex.k_per_v != 2.5
    with pytest.raises(ConfigError):
        cfg.replace(reflex={"q_fast_v_per_s": 1.0})


def test_impossible_calibration_is_refused():
    with pytest.raises(ConfigError, match="upper_flexor"):
        Config.from_toml("[calibration]\nlower_flexor = 0.5\nupper_flexor = 0.2\n")


def test_frozen():
    cfg = Config.default()
    with pytest.raises(Exception):
        cfg.reflex.k_per_v = 3.0
