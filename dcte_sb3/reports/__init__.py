"""What runs write: result.json, plan.png and the console summary."""
