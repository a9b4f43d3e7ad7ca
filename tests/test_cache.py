"""The stage cache behind dcte-run resume=<run dir>."""

import functools

import numpy as np

from dcte_sb3.pipeline.dcte import _decode_replan, _encode_replan
from dcte_sb3.plans.plan import CollisionArea, StageReport
from dcte_sb3.runtime.cache import StageCache, describe_callable, input_digest
from dcte_sb3.stages.replan import Replan, replan_jointly


def test_an_entry_is_stored_atomically_and_read_back(tmp_path):
    cache = StageCache(tmp_path / "cache")
    assert cache.load("stage1_robot1_x") is None
    cache.store("stage1_robot1_x", {"path": [[0, 0], [0, 1]]})
    assert cache.load("stage1_robot1_x") == {"path": [[0, 0], [0, 1]]}
    assert len(cache) == 1 and not list(cache.directory.glob("*.partial"))


def test_a_damaged_entry_counts_as_missing(tmp_path):
    cache = StageCache(tmp_path)
    (tmp_path / "key.json").write_text('{"half": ')
    assert cache.load("key") is None


def test_the_input_digest_tells_inputs_apart_and_is_stable():
    grid = np.zeros((3, 3), dtype=bool)
    other = grid.copy()
    other[1, 1] = True
    assert input_digest(grid, (0, 0), 1) == input_digest(grid.copy(), (0, 0), 1)
    assert input_digest(grid, (0, 0), 1) != input_digest(other, (0, 0), 1)
    assert input_digest(grid, (0, 0), 1) != input_digest(grid, (0, 0), 2)
    # a partial's repr holds a memory address; its description must not
    a, b = functools.partial(replan_jointly, margin=2), functools.partial(replan_jointly, margin=2)
    assert describe_callable(a) == describe_callable(b) != describe_callable(functools.partial(replan_jointly))
    assert "0x" not in describe_callable(a)


def test_a_stage3_result_round_trips():
    area = CollisionArea((0, 2), (1, 4), (0, 3), 2, 6, ((2, 2),))
    replan = Replan(area, (((1, 0), (1, 1)), ((3, 2), (2, 2))), StageReport("joint_replanning", 1.5, 900, True, {}))
    again = _decode_replan(_encode_replan(replan))
    assert again.area == area and again.segments == replan.segments
    assert again.report.env_steps == 900 and again.report.details["resumed"] is True
    with_ends = CollisionArea((0, 2), (1, 4), (0, 3), 2, 6, ((2, 2),), ends=(6, 5))
    assert _decode_replan(_encode_replan(Replan(with_ends, None, replan.report))).area == with_ends
