"""Readers of the SIL's logs and the metrics computed from them: LCM event logs and candump logs
(readers, candump), the tracking metrics (metrics) and the path metrics (pathmetrics)."""
