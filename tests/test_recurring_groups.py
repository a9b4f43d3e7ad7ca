"""A pair that comes back within a few rounds grows with the robots it went round with."""

import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

from dcte_sb3.config import CONF_DIR
from dcte_sb3.pipeline.recurring import RecurringGroups


def test_a_cycle_of_three_pairs_becomes_one_group_on_its_second_return():
    # dense20 instance 0's cycle: (15, 28), then (15, 51), and round again (0-based here)
    memory = RecurringGroups()
    for _ in range(2):
        assert memory.regroup([(15, 28)]) == ([(15, 28)], [])
        assert memory.regroup([(15, 51)]) == ([(15, 51)], [])
    groups, grown = memory.regroup([(15, 28)])
    assert groups == [(15, 28, 51)] and grown == [{"group": [16, 29], "added": [52]}]


def test_with_one_return_a_pair_grows_the_first_time_it_comes_back():
    memory = RecurringGroups(returns=1)
    assert memory.regroup([(15, 28)]) == ([(15, 28)], [])
    assert memory.regroup([(15, 51), (3, 4)]) == ([(15, 51), (3, 4)], [])
    groups, grown = memory.regroup([(15, 28), (7, 9)])
    assert groups == [(15, 28, 51), (7, 9)]
    assert grown == [{"group": [16, 29], "added": [52]}]
    # the grown group is remembered: its pair coming back again grows the same way
    groups, _ = memory.regroup([(28, 51)])
    assert groups == [(15, 28, 51)]


def test_a_robot_in_another_group_of_the_round_is_not_taken():
    memory = RecurringGroups(returns=1)
    memory.regroup([(1, 2)])
    memory.regroup([(2, 3)])
    groups, grown = memory.regroup([(1, 2), (3, 4)])
    assert groups == [(1, 2), (3, 4)] and grown == []


def test_only_the_last_rounds_count_and_the_group_stays_within_max_robots():
    memory = RecurringGroups(within_rounds=1, returns=1)
    memory.regroup([(1, 2)])
    memory.regroup([(2, 3)])
    assert memory.regroup([(1, 2)])[0] == [(1, 2)]  # two rounds back: not the same conflict
    memory = RecurringGroups(max_robots=3, within_rounds=4, returns=1)
    memory.regroup([(1, 2)])
    memory.regroup([(2, 3)])
    memory.regroup([(1, 4)])
    groups, grown = memory.regroup([(1, 2)])
    assert groups == [(1, 2, 3)] and grown == [{"group": [2, 3], "added": [4]}]


@pytest.mark.parametrize("knobs", [{"max_robots": 2}, {"within_rounds": 0}, {"returns": 0}, {"returns": 5}])
def test_bad_settings_are_refused(knobs):
    with pytest.raises(ValueError, match="recurring groups"):
        RecurringGroups(**knobs)


def test_the_conf_group_builds_the_part_on_the_pipeline():
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        on = compose("config", overrides=["pipeline=dcte_resolver", "pipeline/recurring_groups=on"])
        off = compose("config", overrides=["pipeline=dcte_resolver"])
    assert isinstance(instantiate(on.pipeline).recurring_groups, RecurringGroups)
    assert instantiate(off.pipeline).recurring_groups is None
