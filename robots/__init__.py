"""robots package (work in progress)."""

__all__: list[str] = []
