"""The viser web viewer (not implemented yet: see the viewer issue)."""

__all__: list[str] = []
