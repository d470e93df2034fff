"""Transports of the SIL: private network namespaces (netns) and the LCM bus (lcm_bus)."""
