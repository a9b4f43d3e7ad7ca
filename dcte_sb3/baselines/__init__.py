"""What DCTE is compared with: a plain joint-action DQN and Conflict-Based Search."""
