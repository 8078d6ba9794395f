"""The FE run's saturation patterns are looked up in a small hash table (``_kernels.slot_of``):
a table indexed by every mask had 2^(3p) entries for A-priority clipping (2^(2p) for the
dissipative law), 8.6 GB at ten patches and beyond any memory at twelve."""

import numpy as np
import pytest

from flexsim import config
from flexsim.config import Patch
from flexsim.run import _kernels
from flexsim.run.simulate import simulate


def test_slot_table_finds_what_was_put_and_nothing_else():
    slot = np.full((2, 16), -1, dtype=np.int64)
    masks = [0, 1, 7, 1 << 20, (1 << 59) + 3, (1 << 36) - 1]
    for value, mask in enumerate(masks):
        _kernels.slot_insert(slot, mask, value)
    for value, mask in enumerate(masks):
        assert _kernels.slot_of(slot, mask) == value
    assert _kernels.slot_of(slot, 2) == -1 and _kernels.slot_of(slot, 1 << 40) == -1


@pytest.mark.parametrize("law", ["a_priority", "dissipative"])
def test_a_link_with_many_patches_runs_under_clipping(law):
    cfg = config.load(None, ["maneuver.rise_time_s=1", "sim.duration_s=1.5",
                             "pzt.max_voltage_v=5"])
    cfg = cfg.with_patches([Patch(start_m=0.07 * i, k_L=200.0, k_A=200.0) for i in range(12)])
    r = simulate(cfg, law, "fe")
    assert r.stable, r.message
    assert np.abs(r.voltage_v).max() == pytest.approx(5.0)   # it does clip
