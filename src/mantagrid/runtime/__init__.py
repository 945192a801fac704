"""Runs controllers against a Platform at the control rate and logs what happens."""
