"""Adapters to peer libraries measured against stanceplan (optional ``bench`` extra)."""

__all__: list[str] = []
