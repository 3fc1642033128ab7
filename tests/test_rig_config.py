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
        ({"tactile": {"index": {"fingertip": "pinky"}}}, "tactile.index.fingertip"),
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
