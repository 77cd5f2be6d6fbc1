"""Robot models, ladder scenes and collision models (being built: see the scenes issue)."""

__all__: list[str] = []
