import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from scipy.stats import chisquare
from stable_baselines3.common.buffers import NStepReplayBuffer

from dcte_sb3 import PrioritizedDictReplayBuffer, PrioritizedNStepReplayBuffer, PrioritizedReplayBuffer

OBS = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
ACT = spaces.Discrete(4)
SIGNIFICANCE = 0.001  # chance that a correct sampler fails the chi-square test below


def make_buffer(size=16, n_envs=1, **kwargs):
    return PrioritizedReplayBuffer(size, OBS, ACT, device="cpu", n_envs=n_envs, **kwargs)


def fill(buffer, steps, timeout_at=None):
    """Add ``steps`` vector steps; transition (step, env) has reward 10 * step + env."""
    n = buffer.n_envs
    for step in range(steps):
        obs = np.full((n, 3), step, dtype=np.float32) / 100
        rewards = 10.0 * step + np.arange(n)
        dones = np.zeros(n)
        infos = [{} for _ in range(n)]
        if timeout_at is not None and step == timeout_at:
            dones[:] = 1.0
            infos = [{"TimeLimit.truncated": env % 2 == 0} for env in range(n)]
        buffer.add(obs, obs + 0.01, np.arange(n) % 4, rewards, dones, infos)


@pytest.mark.parametrize("n_envs", [1, 4])
def test_sample_shapes(n_envs):
    buffer = make_buffer(size=32, n_envs=n_envs)
    fill(buffer, 5)
    batch = buffer.sample(7)
    assert batch.observations.shape == (7, 3) and batch.next_observations.shape == (7, 3)
    assert batch.actions.shape == (7, 1)
    for field in (batch.rewards, batch.dones, batch.weights):
        assert field.shape == (7, 1) and field.dtype == th.float32
    assert batch.indices.shape == (7,) and batch.indices.dtype == np.int64
    assert batch.discounts is None
    assert batch._fields[:5] == ("observations", "actions", "next_observations", "dones", "rewards")


def test_every_env_is_sampled_and_fields_stay_aligned():
    buffer = make_buffer(size=32, n_envs=4)
    fill(buffer, 6)
    batch = buffer.sample(400)
    step, env = np.divmod(batch.indices, 4)
    assert set(env.tolist()) == {0, 1, 2, 3}
    np.testing.assert_allclose(batch.rewards.numpy().ravel(), 10.0 * step + env)
    np.testing.assert_allclose(batch.observations.numpy()[:, 0], step / 100, rtol=1e-6)
    np.testing.assert_array_equal(batch.actions.numpy().ravel(), env % 4)


def test_timeouts_are_not_terminal():
    buffer = make_buffer(size=32, n_envs=4)
    fill(buffer, 4, timeout_at=2)
    batch = buffer.sample(2000)
    step, env = np.divmod(batch.indices, 4)
    dones = batch.dones.numpy().ravel()
    np.testing.assert_array_equal(dones, ((step == 2) & (env % 2 == 1)).astype(np.float32))


def test_sampling_frequencies_are_proportional_to_priority():
    np.random.seed(0)
    buffer = make_buffer(size=8, alpha=1.0)
    fill(buffer, 5)
    td_errors = np.array([1.0, 2.0, 3.0, 4.0, 10.0])
    buffer.update_priorities(np.arange(5), td_errors)
    counts = np.zeros(5)
    for _ in range(200):
        counts += np.bincount(buffer.sample(32).indices, minlength=5)
    expected = (td_errors + buffer.epsilon) / (td_errors + buffer.epsilon).sum() * counts.sum()
    assert chisquare(counts, expected).pvalue > SIGNIFICANCE
    # and a uniform sampler would fail the same test
    assert chisquare(counts, np.full(5, counts.sum() / 5)).pvalue < SIGNIFICANCE


def test_alpha_flattens_priorities():
    buffer = make_buffer(size=8, alpha=0.5)
    fill(buffer, 2)
    buffer.update_priorities(np.array([0, 1]), np.array([4.0, 16.0]))
    np.testing.assert_allclose(buffer.tree.priorities[:2], np.sqrt([4.0, 16.0] + np.array(buffer.epsilon)))


def test_importance_sampling_weights_formula():
    buffer = make_buffer(size=8, alpha=1.0, beta0=0.5)
    fill(buffer, 4)
    buffer.update_priorities(np.arange(4), np.array([1.0, 2.0, 3.0, 6.0]))
    batch = buffer.sample(64)
    priorities = buffer.tree.priorities[:4]
    probabilities = priorities / priorities.sum()
    raw = (4 * probabilities[batch.indices]) ** -0.5
    np.testing.assert_allclose(batch.weights.numpy().ravel(), raw / raw.max(), rtol=1e-6)
    assert batch.weights.max() == pytest.approx(1.0)


def test_batches_drawn_at_once_are_each_sampled_by_priority_with_their_own_weights():
    np.random.seed(0)
    buffer = make_buffer(size=8, alpha=1.0, beta0=0.5)
    fill(buffer, 4)
    buffer.update_priorities(np.arange(4), np.array([1.0, 2.0, 3.0, 6.0]))
    priorities = buffer.tree.priorities[:4]
    counts = np.zeros((3, 4))
    for _ in range(300):
        batches = buffer.sample_batches(8, 3)
        assert len(batches) == 3
        for k, batch in enumerate(batches):
            assert batch.weights.shape == (8, 1) and batch.indices.shape == (8,)
            np.testing.assert_allclose(batch.rewards.numpy().ravel(), 10.0 * batch.indices)
            # IS weights over the batch's own maximum, as one sample() gives them
            raw = (4 * priorities[batch.indices] / priorities.sum()) ** -0.5
            np.testing.assert_allclose(batch.weights.numpy().ravel(), raw / raw.max(), rtol=1e-6)
            counts[k] += np.bincount(batch.indices, minlength=4)
    for k in range(3):
        assert chisquare(counts[k], priorities / priorities.sum() * counts[k].sum()).pvalue > SIGNIFICANCE


def test_batches_of_one_draw_are_normalised_apart():
    # Two strata of 6 each: the second value always lands on transition 3 (priority 6), the first
    # on 0, 1 or 2, so a batch's largest weight is 1 only if it is normalised on its own.
    np.random.seed(1)
    buffer = make_buffer(size=8, alpha=1.0, beta0=1.0)
    fill(buffer, 4)
    buffer.update_priorities(np.arange(4), np.array([1.0, 2.0, 3.0, 6.0]))
    firsts = set()
    for batch in buffer.sample_batches(2, 40):
        assert batch.indices[1] == 3 and batch.weights.max().item() == pytest.approx(1.0)
        firsts.add(int(batch.indices[0]))
    assert firsts == {0, 1, 2}


def test_a_transition_given_twice_takes_its_last_td_error():
    buffer = make_buffer(size=8, alpha=1.0)
    fill(buffer, 3)
    buffer.update_priorities(np.array([1, 2, 1]), np.array([5.0, 3.0, 7.0]))
    np.testing.assert_allclose(buffer.tree.priorities[1:3], np.array([7.0, 3.0]) + buffer.epsilon)


def test_new_transitions_get_the_maximum_priority():
    buffer = make_buffer(size=8, alpha=1.0)
    fill(buffer, 2)
    buffer.update_priorities(np.array([0, 1]), np.array([5.0, 0.5]))
    fill(buffer, 1)
    assert buffer.tree.priorities[2] == pytest.approx(5.0 + buffer.epsilon)


def test_wrap_around_overwrites_the_oldest_transitions_and_their_priorities():
    buffer = make_buffer(size=4, n_envs=2, alpha=1.0)  # SB3 divides: 2 slots per env
    fill(buffer, 2)
    buffer.update_priorities(np.arange(4), np.array([0.1, 0.2, 0.3, 0.4]))
    obs = np.zeros((2, 3), dtype=np.float32)
    buffer.add(obs, obs, np.array([0, 1]), np.array([20.0, 21.0]), np.zeros(2), [{}, {}])  # a third step
    assert buffer.full and buffer.n_transitions == 4
    np.testing.assert_allclose(buffer.rewards[0], [20.0, 21.0])  # slot 0 now holds step 2
    np.testing.assert_allclose(buffer.rewards[1], [10.0, 11.0])  # slot 1 still holds step 1
    # slot 0's transitions are new: they get the largest priority seen; slot 1's keep theirs
    priorities = buffer.tree.priorities
    np.testing.assert_allclose(priorities[:2], buffer.max_priority)
    np.testing.assert_allclose(priorities[2:], [0.3 + buffer.epsilon, 0.4 + buffer.epsilon])


def test_beta_annealing():
    buffer = make_buffer(beta0=0.4, final_beta=1.0)
    buffer.anneal_beta(0.0)
    assert buffer.beta == pytest.approx(0.4)
    buffer.anneal_beta(0.5)
    assert buffer.beta == pytest.approx(0.7)
    buffer.anneal_beta(2.0)
    assert buffer.beta == pytest.approx(1.0)


def test_priority_update_accepts_tensors():
    buffer = make_buffer(alpha=1.0)
    fill(buffer, 3)
    buffer.update_priorities(np.array([2]), th.tensor([[7.0]]))
    assert buffer.tree.priorities[2] == pytest.approx(7.0 + buffer.epsilon)


def test_reset_clears_priorities():
    buffer = make_buffer()
    fill(buffer, 3)
    buffer.reset()
    assert buffer.n_transitions == 0 and buffer.tree.total == 0.0
    with pytest.raises(ValueError, match="empty"):
        buffer.sample(4)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"alpha": -0.1}, "alpha"),
        ({"beta0": 1.5}, "beta0"),
        ({"epsilon": 0.0}, "epsilon"),
    ],
)
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        make_buffer(**kwargs)


# --- SB3's memory-efficient layout ----------------------------------------------------------


def fill_chain(buffer, steps):
    """A trajectory whose next observation is the following observation (the layout's premise)."""
    n = buffer.n_envs
    for step in range(steps):
        obs = np.full((n, 3), step, dtype=np.float32) / 100
        buffer.add(obs, obs + 0.01, np.zeros(n), 10.0 * step + np.arange(n), np.zeros(n), [{} for _ in range(n)])


def test_memory_efficient_layout_never_samples_the_slot_being_overwritten():
    buffer = make_buffer(size=8, n_envs=2, optimize_memory_usage=True, handle_timeout_termination=False)
    assert not hasattr(buffer, "next_observations")  # half the observation memory, as in SB3
    fill_chain(buffer, 7)  # wraps: slot pos now holds the next observation of the newest step
    assert buffer.full
    broken = buffer.pos * 2 + np.arange(2)
    np.testing.assert_array_equal(buffer.tree.priorities[broken], 0.0)
    batch = buffer.sample(2000)
    assert not np.isin(batch.indices, broken).any()
    # every next observation is its own transition's: observation + 0.01
    np.testing.assert_allclose(batch.next_observations.numpy(), batch.observations.numpy() + 0.01, atol=1e-6)


# --- Dict observations ------------------------------------------------------------------------

DICT_OBS = spaces.Dict({"cell": spaces.Discrete(16), "offset": spaces.Box(-1.0, 1.0, (2,), np.float32)})


def test_dict_buffer_samples_by_priority_and_keeps_keys_aligned():
    buffer = PrioritizedDictReplayBuffer(16, DICT_OBS, ACT, device="cpu", n_envs=2, alpha=1.0)
    for step in range(4):
        obs = {"cell": np.array([step, step + 8]), "offset": np.full((2, 2), step / 10, dtype=np.float32)}
        following = {"cell": obs["cell"] + 1, "offset": obs["offset"]}
        buffer.add(obs, following, np.array([0, 1]), 10.0 * step + np.arange(2), np.zeros(2), [{}, {}])
    buffer.update_priorities(np.arange(8), np.array([0, 0, 0, 0, 0, 0, 5.0, 1.0]))  # step 3 preferred
    batch = buffer.sample(500)
    step, env = np.divmod(batch.indices, 2)
    np.testing.assert_array_equal(batch.observations["cell"].numpy().ravel(), step + 8 * env)
    np.testing.assert_array_equal(batch.next_observations["cell"].numpy().ravel(), step + 8 * env + 1)
    np.testing.assert_allclose(batch.rewards.numpy().ravel(), 10.0 * step + env)
    assert (step == 3).mean() > 0.95 and batch.weights.shape == (500, 1)
    for batch in buffer.sample_batches(50, 3):  # drawn at once, split key by key
        step, env = np.divmod(batch.indices, 2)
        np.testing.assert_array_equal(batch.observations["cell"].numpy().ravel(), step + 8 * env)
        np.testing.assert_array_equal(batch.next_observations["cell"].numpy().ravel(), step + 8 * env + 1)
        assert batch.observations["offset"].shape == (50, 2) and batch.weights.shape == (50, 1)
    with pytest.raises(ValueError, match="needs a Dict observation space"):
        PrioritizedDictReplayBuffer(16, OBS, ACT)


# --- n-step returns -------------------------------------------------------------------------


def test_n_step_samples_are_sb3s_n_step_transitions():
    kwargs = dict(n_steps=3, gamma=0.5)
    ours = PrioritizedNStepReplayBuffer(12, OBS, ACT, device="cpu", alpha=1.0, **kwargs)
    theirs = NStepReplayBuffer(12, OBS, ACT, device="cpu", **kwargs)
    for buffer in (ours, theirs):
        for step in range(10):  # an episode ends at step 4, a time limit cuts one at step 7
            obs = np.full((1, 3), step, dtype=np.float32) / 100
            done = np.array([float(step in (4, 7))])
            infos = [{"TimeLimit.truncated": step == 7}]
            buffer.add(obs, obs + 0.01, np.array([step % 4]), np.array([float(step + 1)]), done, infos)
    for batch in [ours.sample(400), *ours.sample_batches(200, 2)]:
        reference = theirs._get_samples(batch.indices)  # one env: the tree index is the slot
        for field in ("observations", "actions", "next_observations", "dones", "rewards", "discounts"):
            np.testing.assert_allclose(getattr(batch, field).numpy(), getattr(reference, field).numpy(), err_msg=field)
    positions = batch.indices
    # e.g. slot 3: rewards 4 then 5, the episode ends at 4: return 4 + 0.5 * 5, no bootstrap
    row = np.flatnonzero(positions == 3)[0]
    assert batch.rewards[row].item() == pytest.approx(6.5) and batch.dones[row].item() == 1.0
