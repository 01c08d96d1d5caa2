"""Shipped mission scenarios (YAML package data); see `gcs.gpp.scenario`."""
