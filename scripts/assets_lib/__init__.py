"""Helpers for scripts/build_assets.py (kimono sample assets)."""
