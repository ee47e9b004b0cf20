import os
import sys

from hypothesis import HealthCheck, settings

sys.path.insert(0, os.path.dirname(__file__))

# Deterministic by default: CI replays the same examples every run.
# BSOLID_HYPOTHESIS_EXAMPLES=N and BSOLID_HYPOTHESIS_RANDOM=1 search wider by hand.
settings.register_profile(
    "ci",
    max_examples=int(os.environ.get("BSOLID_HYPOTHESIS_EXAMPLES", "60")),
    derandomize=not os.environ.get("BSOLID_HYPOTHESIS_RANDOM"),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile("ci")
