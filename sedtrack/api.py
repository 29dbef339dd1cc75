"""The Python face (placeholder)."""
