"""dcte_sb3: the DCTE multi-robot path-planning strategy as a Stable-Baselines3 plugin."""

from dcte_sb3 import envs as envs
from dcte_sb3.world import ScenarioError, load_scenario

__version__ = "0.1.0"

__all__ = ["ScenarioError", "__version__", "load_scenario"]
