import pytest

from handsdk.config import seed_rig_config
from handsdk.interfaces import JointTarget, State
from handsdk.rig import RealTimeTimebase, Rig


def test_tick_advances_exactly_one_control_period():
    with Rig.from_config(seed_rig_config()) as rig:
        t0 = rig.time
        for _ in range(10):
            rig.tick()
        assert rig.time == pytest.approx(t0 + 10 * rig.period)


def test_observe_gathers_every_device_on_rig_time():
    with Rig.from_config(seed_rig_config()) as rig:
        rig.tick()
        obs = rig.observe()
        assert set(obs.tactile) == {"index", "thumb"} and set(obs.wrenches) == {"index", "thumb"}
        assert obs.hand.timestamp == pytest.approx(obs.time)
        assert all(f.timestamp == pytest.approx(obs.time) for f in obs.tactile.values())


def test_all_devices_share_one_world_and_close_together():
    rig = Rig.from_config(seed_rig_config())
    worlds = {id(dev.world) for dev in rig.devices()}
    assert len(worlds) == 1
    with pytest.raises(RuntimeError):
        with rig:
            rig.hand.command(JointTarget(rig.hand.read().positions))
            raise RuntimeError("boom")
    assert all(dev.state is State.CLOSED for dev in rig.devices())


def test_commands_move_the_simulated_hand():
    with Rig.from_config(seed_rig_config()) as rig:
        q0 = rig.hand.read().positions
        target = q0.copy()
        target[1] += 0.2
        for _ in range(100):
            rig.hand.command(JointTarget(target))
            rig.tick()
        assert rig.hand.read().positions[1] == pytest.approx(target[1], abs=0.02)


def test_real_time_timebase_counts_late_ticks():
    tb = RealTimeTimebase()
    tb.tick(1e-4)
    import time

    time.sleep(0.002)
    tb.tick(1e-4)
    assert tb.late_ticks >= 1
