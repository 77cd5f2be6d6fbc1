"""PyBullet replay and the paper's experiments (not implemented yet: see the sim issue)."""

__all__: list[str] = []
