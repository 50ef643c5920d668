"""Embedded maps (YAML); `paper_like` is the default."""
