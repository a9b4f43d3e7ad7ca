"""The one error type of scenario loading and validation."""


class ScenarioError(ValueError):
    """A scenario file or object is invalid; the message names the file, the robot and the cell."""
