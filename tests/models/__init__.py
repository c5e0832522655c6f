"""Tests of the SDF models in models/ (written by tools/generate_models.py)."""
