"""What is measured from a run's recorded facts.

Trip metrics (:mod:`~eventswarm.metrics.trips`: t_conv, round trips, navigation
delays, forager stints), social entropy (:mod:`~eventswarm.metrics.entropy`),
recovery from faults (:mod:`~eventswarm.metrics.recovery`) and where the beacons
are at T (:mod:`~eventswarm.metrics.beacons`).
"""
