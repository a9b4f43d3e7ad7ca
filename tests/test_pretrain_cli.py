"""``dcte-pretrain`` and the resolver's artefact (dcte_sb3/cli/pretrain.py, dcte_sb3/rl/resolver.py)."""

import json
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from stage3_cases import corridor, resting_and_passing

from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.rl.resolver import (
    RESOLVER_ENV,
    SHIPPED,
    ResolverArtefactError,
    config_digest,
    load_resolver,
    new_resolver,
    resolver_rollout,
    save_resolver,
    stand_in_window,
)
from dcte_sb3.search.joint_rules import is_valid_joint_plan
from dcte_sb3.stages.replan import collision_area, conflict_partners, window_env

TINY = [
    "windows=12", "eval_windows=3", "dagger_rounds=1", "settings.gradient_steps=20", "settings.batch_size=16",
    "network.channels=[4,8]", "network.net_arch=[32]", "threads=1", "progress_bar=false", "log_interval=10",
]  # fmt: skip


def _pretrain(run_dir, *overrides):
    command = [sys.executable, "-m", "dcte_sb3.cli.pretrain", f"hydra.run.dir={run_dir}", *overrides]
    return subprocess.run(command, capture_output=True, text=True, timeout=300)


def test_dcte_pretrain_on_a_tiny_config_gives_the_same_weights_for_its_seed(tmp_path):
    artefacts = []
    for name in ("first", "second"):
        done = _pretrain(tmp_path / name, *TINY)
        assert done.returncode == 0, done.stderr
        assert "greedy rollouts solve" in done.stdout
        artefacts.append(zipfile.ZipFile(tmp_path / name / "resolver.zip"))
    first, second = artefacts
    assert first.read("q_net.pt") == second.read("q_net.pt")
    card = json.loads(first.read("card.json"))
    assert card["digest"] == config_digest(card["config"]) == json.loads(second.read("card.json"))["digest"]
    assert card["config"]["windows"] == 12 and card["config"]["network"]["channels"] == [4, 8]
    assert [entry["round"] for entry in card["measured"]["rounds"]] == [0, 1]
    assert card["command"].startswith("dcte-pretrain windows=12")
    # the logger's files: TensorBoard events and the CSV with the losses and the rounds' shares
    assert list((tmp_path / "first").glob("events.out.tfevents.*"))
    header = (tmp_path / "first" / "progress.csv").read_text().splitlines()[0].split(",")
    assert {"train/loss", "train/margin_loss", "train/td_loss", "eval/solved", "train/solved"} <= set(header)
    # another seed, other weights
    assert _pretrain(tmp_path / "third", *TINY, "seed=1").returncode == 0
    assert zipfile.ZipFile(tmp_path / "third" / "resolver.zip").read("q_net.pt") != first.read("q_net.pt")


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("windows=0", "dcte-pretrain: config: windows must be at least 1, got 0"),
        ("+network.depth=3", "dcte-pretrain: unknown key network.depth (known: channels, net_arch, size)"),
        ("network.channels=3", "dcte-pretrain: network.channels must be a list, got 3"),
        ("threads=0", "dcte-pretrain: threads and log_interval must be at least 1, got 0 and 10"),
        ("no_such_key=1", "dcte-pretrain: Could not override 'no_such_key'."),
    ],
)
def test_a_bad_pretrain_config_exits_2_with_one_line(tmp_path, override, message):
    done = _pretrain(tmp_path / "run", *TINY, override)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().splitlines() == [done.stderr.strip()]
    assert done.stderr.startswith(message), done.stderr
    assert not (tmp_path / "run" / "resolver.zip").exists()


NETWORK = {"size": 11, "channels": [4, 8], "net_arch": [32]}
CARD = {"config": {"network": NETWORK, "learning_rate": 1e-3, "gamma": 0.9}}


def test_a_saved_resolver_loads_with_the_same_greedy_actions(tmp_path):
    model = new_resolver(NETWORK, 1e-3, 0.9, seed=3)
    path = save_resolver(model, CARD, tmp_path / "resolver.zip")
    loaded = load_resolver(path)
    observations = np.random.default_rng(0).random((32, *stand_in_window(11).observation_space.shape))
    observations = observations.astype(np.float32)
    # float16 weights: the same greedy actions wherever the two best Q-values are not a near tie
    assert (
        loaded.model.predict(observations, deterministic=True)[0] == model.predict(observations, True)[0]
    ).mean() > 0.9
    assert loaded.card["digest"] == config_digest(CARD["config"]) and loaded.canvas == 11
    assert not list(tmp_path.glob(".*partial"))  # written whole, then renamed


def test_an_artefact_of_another_format_or_a_broken_file_is_refused(tmp_path):
    path = save_resolver(new_resolver(NETWORK, 1e-3, 0.9, seed=0), CARD, tmp_path / "resolver.zip")
    with zipfile.ZipFile(path) as archive:
        card, weights = json.loads(archive.read("card.json")), archive.read("q_net.pt")
    with zipfile.ZipFile(tmp_path / "old.zip", "w") as archive:
        archive.writestr("card.json", json.dumps(card | {"format": 0}))
        archive.writestr("q_net.pt", weights)
    with pytest.raises(ResolverArtefactError, match="a resolver of format 0, this package reads 1"):
        load_resolver(tmp_path / "old.zip")
    (tmp_path / "half.zip").write_bytes(path.read_bytes()[:100])
    with pytest.raises(ResolverArtefactError, match="not a resolver artefact"):
        load_resolver(tmp_path / "half.zip")
    with zipfile.ZipFile(tmp_path / "other.zip", "w") as archive:
        archive.writestr(
            "card.json", json.dumps(card | {"config": card["config"] | {"network": NETWORK | {"net_arch": [8]}}})
        )
        archive.writestr("q_net.pt", weights)
    with pytest.raises(ResolverArtefactError, match="its weights do not fit its network"):
        load_resolver(tmp_path / "other.zip")


def test_the_shipped_resolver_loads_from_the_package():
    resolver = load_resolver()
    assert SHIPPED.is_file() and SHIPPED.stat().st_size < 5_000_000
    assert resolver.card["digest"] == config_digest(resolver.card["config"])
    assert resolver.card["command"].startswith("dcte-pretrain")


@pytest.mark.parametrize("case", [corridor, resting_and_passing], ids=["corridor pass by a siding", "a resting robot"])
def test_the_shipped_resolver_solves_the_unit_windows_without_training(case):
    # the windows of stage 3's first area (margin 2) in tests/stage3_cases.py
    problem, plan = case()
    conflicts = detect_conflicts(plan)
    area = collision_area(problem, plan, (0, 1), conflicts, margin=2, max_conflict_steps=4)
    env = window_env(problem, plan, area, RESOLVER_ENV, unconfirmed=conflict_partners((0, 1), conflicts))
    rollout = resolver_rollout(load_resolver().model, env)
    assert rollout.solved and is_valid_joint_plan(env, [list(step) for step in rollout.positions])
