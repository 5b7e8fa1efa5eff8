"""flexcrane: tipping-load charts of mobile cranes with flexible booms (flexible multibody dynamics)."""
__version__ = "0.1.0"
