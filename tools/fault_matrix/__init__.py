"""The fault matrix (`make faults`, tools/faults.py) by concern."""
