"""Whole-body stance IK with placo (not implemented yet: see the IK issue)."""

__all__: list[str] = []
