"""The resolver's pretraining: DQfD's margin makes the teacher's actions the greedy ones, and a
greedy rollout then follows the teacher's plan; DAgger asks the search from where it went."""

import numpy as np
import pytest
import torch as th

from dcte_sb3.pretrain.resolver import (
    Demonstrations,
    PretrainSettings,
    dagger_demonstrations,
    greedy_rollout,
    pretrain_steps,
    teacher_demonstrations,
)
from dcte_sb3.pretrain.windows import WindowFamilies, windows
from dcte_sb3.rl.canvas import CanvasCNN
from dcte_sb3.rl.per_dqn import PERDQN


@pytest.fixture(scope="module")
def few_windows():
    return [window for _, window in zip(range(6), windows(0, WindowFamilies(sizes=(16,), robots=(10, 16))))]


def resolver(env, **policy_kwargs):
    th.manual_seed(0)
    return PERDQN("MlpPolicy", env, learning_rate=1e-3, gamma=0.9, buffer_size=100, seed=0, policy_kwargs=policy_kwargs)


def test_the_teacher_s_transitions_are_the_window_s_plan(few_windows):
    demonstrations = teacher_demonstrations(few_windows)
    assert len(demonstrations) == sum(len(window.teacher) for window in few_windows)
    assert demonstrations.actions == [action for window in few_windows for action in window.teacher]
    assert sum(demonstrations.dones) == len(few_windows)  # each plan ends in success


def test_pretraining_makes_the_teacher_s_actions_greedy_and_the_rollouts_follow_them(few_windows):
    model = resolver(few_windows[0].env(), net_arch=[64])
    before = [greedy_rollout(model, window.env()).solved for window in few_windows]
    demonstrations = teacher_demonstrations(few_windows)
    settings = PretrainSettings(gradient_steps=600, batch_size=32, target_update_interval=100)
    pretrain_steps(model, demonstrations, settings, np.random.default_rng(0))
    observations, actions, *_ = demonstrations.tensors()
    with th.no_grad():
        greedy = model.q_net(observations).argmax(dim=1)
    assert th.equal(greedy, actions)
    after = [greedy_rollout(model, window.env()) for window in few_windows]
    assert all(rollout.solved for rollout in after) and not all(before)
    for window, rollout in zip(few_windows, after):
        assert len(rollout.states) == len(window.teacher) + 1 and rollout.cost >= 1


def test_dagger_labels_the_states_a_failing_rollout_reaches(few_windows):
    model = resolver(few_windows[0].env(), net_arch=[16])  # untrained: its rollouts fail
    more = dagger_demonstrations(model, few_windows, per_window=2)
    assert len(more) > 0 and all(0 <= action < 25 for action in more.actions)
    combined = Demonstrations.empty()
    combined.extend(teacher_demonstrations(few_windows))
    combined.extend(more)
    assert len(combined) == len(teacher_demonstrations(few_windows)) + len(more)


def test_the_canvas_cnn_reads_the_canvas_and_refuses_other_inputs(few_windows):
    model = resolver(
        few_windows[0].env(),
        net_arch=[32],
        features_extractor_class=CanvasCNN,
        features_extractor_kwargs={"size": 11, "channels": (4, 4)},
    )
    assert model.q_net(th.zeros(3, 8 * 121 + 2)).shape == (3, 25)
    from gymnasium import spaces

    with pytest.raises(ValueError, match="CanvasCNN needs a canvas observation of 11 x 11 cells"):
        CanvasCNN(spaces.Box(0, 1, shape=(100,)), size=11)
