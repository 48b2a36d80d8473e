"""Shared test settings: a fixed hypothesis profile so runs are reproducible."""

from hypothesis import HealthCheck, settings

settings.register_profile(
    "gridform",
    derandomize=True,
    deadline=None,
    max_examples=60,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile("gridform")
