"""Overlay and profile formats: YAML (safe loader) -> frozen, validated objects.

Knows nothing of Pinocchio. Every error names the file, line and dotted key.
"""
