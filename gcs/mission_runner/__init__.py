"""Orchestration of real SIL + onboard daemon + GCS processes for the demo, e2e tests and bench."""
