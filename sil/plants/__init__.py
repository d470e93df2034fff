"""Plant processes of the SIL (Python) and their C twins (tracking_plant.c, lcm/)."""
