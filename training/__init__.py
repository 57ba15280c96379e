"""Training: MA-PPO and its baselines on the arena's own env and observation pipeline."""
