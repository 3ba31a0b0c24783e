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


def test_control_sections_have_units_meanings_and_ranges():
    """Every key of the §9 sections carries a unit and a meaning (what `myotact config` prints)."""
    from dataclasses import fields
    cfg = Config.default()
    for sec in ("emg", "calibration", "contact", "pressure", "feedback", "reflex"):
        for f in fields(getattr(cfg, sec)):
            assert f.metadata["unit"] and f.metadata["meaning"], (sec, f.name)


def test_reflex_defaults_follow_the_agreed_pressure_curve():
    """p_g = 1 V is 2.5 N on the divider curve 5 V·1 kΩ/(1 kΩ + 10 kΩ·(F/1 N)^-1) (team brief)."""
    cfg = Config.default()
    force_n = 2.5
    v = 5.0 * 1e3 / (1e3 + 1e4 / force_n)
    assert cfg.reflex.p_grasp_v == pytest.approx(v)
    assert cfg.reflex.q_fast_v_per_s < 0 and cfg.reflex.p_slow_v < 0


def test_myotact_config_prints_every_key_with_unit():
    from dataclasses import fields
    from click.testing import CliRunner
    from myotact.cli import main
    r = CliRunner().invoke(main, ["config"])
    assert r.exit_code == 0
    cfg = Config.default()
    for sec in ("emg", "calibration", "contact", "pressure", "feedback", "reflex"):
        assert f"[{sec}]" in r.output
        for f in fields(getattr(cfg, sec)):
            line = next(ln for ln in r.output.splitlines() if ln.startswith(f"{f.name} ="))
            assert f"[{f.metadata['unit']}]" in line
    assert Config.from_toml(r.output) == cfg


def test_new_control_keys_validated():
    with pytest.raises(ConfigError, match="notch_q"):
        Config.from_toml("[emg]\nnotch_q = 0\n")
    with pytest.raises(ConfigError, match="rezero_s"):
        Config.from_toml("[calibration]\nrezero_s = 0\n")


def test_participant_keys_that_go_together_are_checked():
    with pytest.raises(ConfigError, match="mvc_site_var_frac = 0.2.*sum to 1"):
        Config.default().replace(participants={"mvc_site_var_frac": 0.2})
    with pytest.raises(ConfigError, match="close_s_min = 0.9 must not exceed close_s_max = 0.8"):
        Config.default().replace(participants={"close_s_min": 0.9, "close_s_max": 0.8})
    ok = Config.default().replace(participants={"mvc_person_var_frac": 0.7,
                                                "mvc_site_var_frac": 0.3})
    assert ok.participants.mvc_site_var_frac == 0.3
