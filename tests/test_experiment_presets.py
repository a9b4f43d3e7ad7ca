"""Every experiment preset (conf/experiment/) composes, and its sweep names only pipelines that
exist, so that a ladder does not fail on its first job."""

import pytest
from hydra import compose, initialize_config_dir

from dcte_sb3.config import CONF_DIR

PRESETS = sorted(path.stem for path in (CONF_DIR / "experiment").glob("*.yaml"))
PIPELINES = {path.stem for path in (CONF_DIR / "pipeline").glob("*.yaml")}


@pytest.mark.parametrize("preset", PRESETS)
def test_an_experiment_preset_composes_and_sweeps_known_pipelines(preset):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose("config", overrides=[f"+experiment={preset}"], return_hydra_config=True)
    params = cfg.hydra.sweeper.params
    assert set(str(params.pipeline).split(",")) <= PIPELINES
    assert cfg.time_limit_s is None or cfg.time_limit_s > 0


def test_the_dense_tuning_maps_are_not_the_dense20_evaluation_maps():
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        tuning = compose("config", overrides=["+experiment=dense_tuning"], return_hydra_config=True)
        evaluation = compose("config", overrides=["+experiment=dense20"], return_hydra_config=True)
    assert tuning.hydra.sweeper.params["scenario.instance"] == "range(100,105)"
    assert evaluation.hydra.sweeper.params["scenario.instance"] == "range(10)"
