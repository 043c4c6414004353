"""pytest-benchmark case: 10 s of closed loop at 1 kHz plant / 100 Hz controller.

Wall time is not asserted (benchmarks measure, tests check correctness); run with
``pytest tests/sim/test_bench_sim.py --benchmark-enable`` to see the numbers.
"""

from swerve.control.simple import FeedforwardPD
from swerve.road import double_lane_change
from swerve.sim import simulate
from swerve.vehicle import COMPACT_SEDAN, make_plant


def test_bench_closed_loop_10s(benchmark):
    path = double_lane_change(90.0)
    plant = make_plant("single-track", COMPACT_SEDAN)
    ctrl = FeedforwardPD(COMPACT_SEDAN)
    res = benchmark(simulate, plant, ctrl, path, 10.0, 25.0)
    assert len(res) == 1001
    assert res.metrics().max_error_m < 1.0  # still tracking: the run did real work
