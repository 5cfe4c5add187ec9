"""Task net: 4 -> 64 (tanh) -> 12, or 6 inputs for double reach."""

import pytest
import torch

from motorloop.models.task_net import TaskNet


@pytest.mark.parametrize("n_in", [4, 6])
def test_maps_instructions_to_12_rnn_inputs(n_in):
    net = TaskNet(n_in)
    assert net(torch.zeros(3, 7, n_in)).shape == (3, 7, 12)
    assert net.hidden.out_features == 64


def test_hidden_layer_is_tanh():
    net = TaskNet(4, seed=0)
    x = torch.randn(5, 4)
    expected = net.output(torch.tanh(net.hidden(x)))
    assert torch.allclose(net(x), expected)


def test_wrong_channel_count_is_a_value_error():
    with pytest.raises(ValueError, match="expects 4"):
        TaskNet(4)(torch.zeros(2, 6))


def test_seed_fixes_the_weights():
    assert torch.equal(TaskNet(seed=3).hidden.weight, TaskNet(seed=3).hidden.weight)
    assert not torch.equal(TaskNet(seed=3).hidden.weight, TaskNet(seed=4).hidden.weight)
