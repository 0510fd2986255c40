"""Figures and animations of gaits, walks and studies (matplotlib)."""
