"""Training: ``bfc train`` (SB3 TD3/SAC/PPO, rsl-rl PPO), run directories, variants, ``bfc compare``, ``bfc sweep``."""
