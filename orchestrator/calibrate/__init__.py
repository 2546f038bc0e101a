"""Calibrators and the objective they share."""
