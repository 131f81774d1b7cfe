"""``sandstorm view``: pictures and movies of a run's grains over its gas speed."""
