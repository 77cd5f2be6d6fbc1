"""Contact sequences and OMPL motion planning (not implemented yet: see the planner issue)."""

__all__: list[str] = []
