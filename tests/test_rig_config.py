"""Bad configuration gets a clear error naming the field."""

import json

import pytest

from handsdk.config import parse_rig_config, seed_rig_config
from handsdk.interfaces import ConfigurationError


@pytest.mark.parametrize(
    "patch, field",
    [
        ({"hand": {"bogus": 1}}, "hand.bogus"),
        ({"hand": {"max_step": -1}}, "hand.max_step"),
        ({"sim": {"timestep": -0.001}}, "sim.timestep"),
        ({"sim": {"object": {"size": 0.5}}}, "sim.object.size"),
        ({"sim": {"object": {"shape": "banana"}}}, "sim.object.shape"),
        ({"sim": {"control_period": 0.0105}}, "sim"),
        ({"tactile": {"index": {}}}, "tactile.index.fingertip"),
        ({"hand": {"backend": "warp_drive"}}, "hand.backend"),
        ({"colour": "red"}, "colour"),
    ],
)
def test_errors_name_the_field(patch, field):
    cfg = seed_rig_config()
    for key, value in patch.items():
        cfg[key] = value
    with pytest.raises(ConfigurationError) as err:
        parse_rig_config(cfg)
    assert field in str(err.value)


def test_unknown_backend_lists_the_known_ones():
    with pytest.raises(ConfigurationError, match="mujoco"):
        parse_rig_config({"hand": {"backend": "warp_drive"}})


def test_config_from_a_json_file(tmp_path):
    path = tmp_path / "rig.json"
    path.write_text(json.dumps(seed_rig_config(seed=3)))
    cfg = parse_rig_config(path)
    assert cfg.sim.seed == 3
    assert {role for role, _, _ in cfg.devices()} == {"hand", "stage", "tactile", "force_torque"}


def test_unreadable_file_is_a_configuration_error(tmp_path):
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ConfigurationError, match="bad.json"):
        parse_rig_config(tmp_path / "bad.json")


def test_the_registry_is_the_entry_points_and_its_keys_are_folder_names():
    import tomllib
    from pathlib import Path

    from handsdk.backends import BUILTIN, backend_class

    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert pyproject["project"]["entry-points"]["handsdk.backends"] == BUILTIN
    for key, target in BUILTIN.items():
        role, backend = key.split(".")
        parts = target.split(":")[0].split(".")
        if parts[1] == "drivers":  # a hardware driver is named by its folder
            assert backend == parts[2], key
        cls = backend_class(role, backend)
        assert cls.Config.model_fields["backend"].default == backend, key  # type: ignore[attr-defined]


def test_find_device_picks_one_device_of_a_role_and_backend():
    cfg = parse_rig_config(seed_rig_config())
    name, found = cfg.find_device("tactile", "mujoco", "thumb")
    assert name == "thumb" and found.backend == "mujoco"
    assert cfg.find_device("hand", "mujoco")[0] == "hand"
    with pytest.raises(ConfigurationError, match="has 2 tactile device on backend 'mujoco' \\(index, thumb\\): name one"):
        cfg.find_device("tactile", "mujoco")
    with pytest.raises(ConfigurationError, match="has no stage device on backend 'xyz_stage'"):
        cfg.find_device("stage", "xyz_stage")


def test_rigs_are_named_as_the_commands_name_them(tmp_path):
    from handsdk.named_rigs import rig_config_of

    assert rig_config_of("seed", object={"shape": "cube", "size": 0.03}).sim.object.shape == "cube"
    path = tmp_path / "rig.json"
    path.write_text(json.dumps(seed_rig_config(seed=4)))
    assert rig_config_of(path).sim.seed == 4
    with pytest.raises(ConfigurationError, match="missing.json"):
        rig_config_of(tmp_path / "missing.json")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(ConfigurationError, match="not a JSON object"):
        rig_config_of(tmp_path / "list.json")


def test_a_fingertip_the_hand_lacks_is_named_when_the_rig_is_built():
    # which fingers carry sensors depends on the world's hand and fingertip modules: the rig
    # checks it when it builds the world, not the configuration model
    from handsdk.rig import Rig

    cfg = seed_rig_config()
    cfg["tactile"] = {"index": {"fingertip": "pinky"}}
    with pytest.raises(ConfigurationError, match="pinky fingertip has no taxels; these have: index, thumb"):
        Rig.from_config(cfg)
