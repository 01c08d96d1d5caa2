from core_fixtures import cfg, clock, core  # noqa: F401  (fixtures)
