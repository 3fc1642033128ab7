"""Seed 001 architectures I-V against its Table I."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.contract import INPUT_SHAPES
from handsdk.models.registry import build
from handsdk.models.seed001 import Seed001Net

torch.set_num_threads(1)

# Table I: (input to the FC (all) stack, output size, first conv in channels or None)
TABLE_I = {
    "seed001-I": (40, 164, 3),
    "seed001-II": (40, 68, 1),
    "seed001-III": (28, 152, 3),
    "seed001-IV": (20, 20, None),
    "seed001-V": (200, 164, None),
}


def batch(n: int = 3, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return {k: torch.rand(n, *s, generator=g) * 2 - 1 for k, s in INPUT_SHAPES.items()}


@pytest.mark.parametrize("name", list(TABLE_I))
def test_layers_match_table_i(name: str) -> None:
    n_all, n_out, conv_in = TABLE_I[name]
    net = build(name)
    linears = [m for m in net.body if isinstance(m, nn.Linear)]
    assert linears[0].in_features == n_all
    assert [m.out_features for m in linears] == [100, 150]
    assert net.head.out_features == n_out == net.output_size
    convs = [m for m in net.modules() if isinstance(m, nn.Conv2d)]
    if conv_in is None:
        assert not convs
    else:
        # four 3x3 stride-1 convolutions per fingertip, no weight sharing
        assert len(convs) == 8 and convs[0].in_channels == conv_in
        assert [c.out_channels for c in convs[:4]] == [14, 28, 56, 112]
        assert all(c.kernel_size == (3, 3) and c.stride == (1, 1) for c in convs)
        assert convs[0].weight.data_ptr() != convs[4].weight.data_ptr()
        fc = [m.out_features for m in net.encoder.compress if isinstance(m, nn.Linear)]
        assert fc == [2000, 200, 20]


def test_dropout_where_the_paper_puts_it() -> None:
    net = build("seed001-I")
    # 2nd and 3rd conv of each fingertip, 1st and 2nd FC (uSkin), 1st FC (all)
    assert sum(isinstance(m, nn.Dropout) for m in net.modules()) == 2 * 2 + 2 + 1
    assert all(m.p == 0.5 for m in net.modules() if isinstance(m, nn.Dropout))


def small(**kw: object) -> Seed001Net:
    torch.manual_seed(0)
    return Seed001Net(tactile_fc=(32, 20), **kw).eval()  # type: ignore[arg-type]


def test_output_depends_only_on_the_inputs_an_architecture_has() -> None:
    b = batch()
    changed = dict(b, tactile=b["tactile"] + 0.5)
    no_wrench = dict(b, wrench=b["wrench"] + 0.5)
    with torch.no_grad():
        assert not torch.allclose(small()(b)[0], small()(changed)[0])
        assert torch.equal(small(tactile_axes="none")(b)[0], small(tactile_axes="none")(changed)[0])
        assert torch.equal(small(use_wrench=False)(b)[0], small(use_wrench=False)(no_wrench)[0])
        # U1D reads the normal axis only: shear changes nothing
        shear = b["tactile"].clone()
        shear[:, :, :2] += 0.5
        z_net = small(tactile_axes="z")
        assert torch.equal(z_net(b)[0], z_net(dict(b, tactile=shear))[0])


def test_any_leading_dimensions_and_eval_determinism() -> None:
    net = small()
    seq = {k: torch.zeros(2, 5, *s) for k, s in INPUT_SHAPES.items()}
    with torch.no_grad():
        out, state = net(seq)
        assert out.shape == (2, 5, 164) and state is None
        assert torch.equal(net(batch())[0], net(batch())[0])


def test_bad_configuration_and_missing_keys() -> None:
    with pytest.raises(ConfigurationError):
        Seed001Net(encoder="flat", tactile_axes="z")
    with pytest.raises(ConfigurationError):
        small().check_batch({"joints": torch.zeros(1, 8)})
    with pytest.raises(ConfigurationError):
        small().check_batch(dict(batch(), tactile=torch.zeros(1, 2, 3, 5, 6)))
