"""The configuration schema: the documented defaults, and a clear error for each class of bad input."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from robot_app.config import Config, ConfigError, load_config

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "config.yaml"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


def test_config_yaml_is_the_schema_default() -> None:
    assert load_config(DEFAULT) == Config()


def test_every_value_in_config_yaml_is_commented() -> None:
    for number, line in enumerate(DEFAULT.read_text().splitlines(), 1):
        if re.match(r"^\s*[a-z_]+:\s*[^\s#]", line):
            assert "#" in line, f"config.yaml line {number} has no comment: {line!r}"


def test_config_yaml_sets_every_schema_key() -> None:
    def leaves(model: dict, prefix: str = "") -> set[str]:
        out = set()
        for key, value in model.items():
            out |= leaves(value, f"{prefix}{key}.") if isinstance(value, dict) else {prefix + key}
        return out

    assert leaves(yaml.safe_load(DEFAULT.read_text())) == leaves(Config().model_dump())


def test_unknown_key_names_key_and_file(tmp_path: Path) -> None:
    path = write(tmp_path, "trajectory:\n  n_pointz: 5\n")
    with pytest.raises(ConfigError) as err:
        load_config(path)
    assert "trajectory.n_pointz" in str(err.value) and str(path) in str(err.value)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("trajectory:\n  n_points: 0\n", "trajectory.n_points"),
        ("trajectory:\n  n_points: many\n", "trajectory.n_points"),
        ("motion:\n  max_velocity: [-1, 1, 1, 1, 1, 1, 1, 1]\n", "motion.max_velocity.0"),
        ("drivers:\n  robotiq:\n    port: 5\n", "drivers.robotiq.port"),
        ("backend: real\n", "backend"),
        ("trajectory:\n  camera_direction: [1, 0]\n", "trajectory.camera_direction"),
        ("motion:\n  speed_factor: 1.5\n", "motion.speed_factor"),
        ("motion:\n  max_jerk: [1, 2]\n", "motion"),
    ],
)
def test_bad_values_name_the_key_and_the_file(tmp_path: Path, text: str, key: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    message = str(err.value)
    assert f"{path}: {key}" in message


def test_overrides_apply_dotted_keys_with_yaml_values() -> None:
    config = load_config(DEFAULT, ["trajectory.n_points=50", "trajectory.ellipse.center=[0.6, 0.1, 0.5]"])
    assert config.trajectory.n_points == 50
    assert config.trajectory.ellipse.center == (0.6, 0.1, 0.5)


def test_bad_override_names_the_override() -> None:
    with pytest.raises(ConfigError) as err:
        load_config(DEFAULT, ["trajectory.n_points=0"])
    assert "--set trajectory.n_points=0: trajectory.n_points" in str(err.value)


@pytest.mark.parametrize(
    ("item", "fragment"),
    [
        ("trajectory.n_pointz=3", "unknown key 'trajectory.n_pointz'"),
        ("seed.value=3", "'seed' is a value, not a section"),
        ("no_equals_sign", "expected dotted.key=value"),
        ("seed=[1, 2", "not valid YAML"),
    ],
)
def test_malformed_overrides_are_refused(item: str, fragment: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(fragment)):
        load_config(DEFAULT, [item])


def test_missing_and_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such configuration file"):
        load_config(tmp_path / "absent.yaml")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(write(tmp_path, "trajectory: [unclosed\n"))
    with pytest.raises(ConfigError, match="must be a mapping"):
        load_config(write(tmp_path, "- a list\n"))


def test_empty_file_means_defaults(tmp_path: Path) -> None:
    assert load_config(write(tmp_path, "")) == Config()
