"""labriform: simulator and design tool for pectoral-fin robotic fish with feathering joints."""
__version__ = "0.1.0"
